#include "armorflow/cfd/FlowSolver.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <istream>
#include <limits>
#include <ostream>

#include "Parallel.hpp"
#include "armorflow/cfd/ConvectionScheme.hpp"
#include "armorflow/cfd/Ergun.hpp"
#include "armorflow/cfd/PoissonSystem.hpp"
#include "armorflow/cfd/PressureSolver.hpp"
#include "armorflow/cfd/TurbulenceModel.hpp"
#include "armorflow/common/BinaryIo.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::cfd {

const char* toString(BoundaryType t) {
  switch (t) {
    case BoundaryType::Wall:
      return "wall";
    case BoundaryType::Inlet:
      return "inlet";
    case BoundaryType::Outlet:
      return "outlet";
    case BoundaryType::Outflow:
      return "outflow";
    case BoundaryType::FreeSlip:
      return "free-slip";
    case BoundaryType::Symmetry:
      return "symmetry";
  }
  return "?";
}

const char* faceName(int face) {
  static const char* n[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  return (face >= 0 && face < 6) ? n[face] : "?";
}

namespace {

using detail::deterministicSum;

// Padded storage of a structured block: 2 ghost layers in x and y, and in z when nz > 1.
struct Layout {
  std::array<int, 3> n{1, 1, 1};
  std::array<int, 3> g{0, 0, 0};
  std::array<long, 3> s{1, 0, 0};
  std::size_t size = 0;
  void init(const std::array<int, 3>& counts, bool three) {
    n = counts;
    g = {2, 2, three ? 2 : 0};
    s[0] = 1;
    s[1] = n[0] + 2 * g[0];
    s[2] = s[1] * (n[1] + 2 * g[1]);
    size = static_cast<std::size_t>(s[2]) * static_cast<std::size_t>(n[2] + 2 * g[2]);
  }
  long idx(int i, int j, int k) const { return (i + g[0]) + s[1] * (j + g[1]) + s[2] * (k + g[2]); }
};

enum FaceType : std::uint8_t { Unknown = 0, Fixed = 1, OutletP = 2, Outflow = 3 };

constexpr std::uint32_t kSaveVersion = 4;  // 2: + k, eps; 3: + particle diameters; 4: + drag beta
constexpr char kMagic[8] = {'A', 'F', 'C', 'F', 'D', 'S', 'T', '1'};

}  // namespace

struct FlowSolver::Impl {
  CfdSettings set;
  GridSpec grid;
  Logger log{"cfd"};
  bool three = false;
  int ndim = 2;
  std::array<double, 3> h{1, 1, 1}, A{1, 1, 1};
  double V = 1.0, rho = 1000.0, nu = 1e-6;
  Layout Lc;
  std::array<Layout, 3> Lf;
  const ConvectionScheme* conv = nullptr;
  std::unique_ptr<PressureSolver> psolver;
  std::unique_ptr<TurbulenceModel> turb;

  // Face fields per component.
  std::array<std::vector<double>, 3> u, uOld, F, epsF, epsFOld, aP, b, dco, src, srcBeta, unitInlet;
  // Outlet faces: d(outward velocity)/d(its value without the total-pressure drop), < 1 on
  // faces taking inflow with backflowTotalPressure (the linearised quadratic), else 1.
  std::array<std::vector<double>, 3> outletGain;
  std::array<std::array<std::vector<double>, 6>, 3> nb;
  std::array<std::vector<std::uint8_t>, 3> ftype, solidInt;
  // Cell fields (Lc layout).
  std::vector<double> p, eps, epsOld, epsTarget, nuEff, nut, kTurb, grainD, Kres, wallDist, strain;
  // Per cell, m: Sauter-mean diameter of the DEM particles (porous k-epsilon terms only).
  std::vector<double> partD;
  // k-epsilon (cell fields, Lc layout): kTurb is k; dissip is eps (m^2/s^3); old values of the
  // time step; coefficients of the cell-centred scalar transport.
  std::vector<double> dissip, kOld, dissOld, tAp, tB, prodK, epsWall, srcPk, srcPe;
  std::array<std::vector<double>, 6> tNb;
  std::vector<std::uint8_t> wallCell;  // 1 = eps fixed by the wall function
  bool keps = false, turbInit = false;
  std::vector<Vec3> solidVel, cellSource;
  std::vector<double> cellBeta;  // kg/s per cell: implicit part of the particles' drag reaction
  std::vector<std::uint8_t> solid;
  PoissonSystem ps;
  std::vector<double> pc;

  double simTime = 0.0, lastDt = 0.0, Uin = 0.0, delta = 1.0;
  double uinMax = 0.0;  // m/s, the largest |Uin| so far (reference of the speed limit)
  bool hasOutlet = false;
  long clamped = 0;
  Vec3 applied{0, 0, 0}, dropped{0, 0, 0};
  std::vector<ProbeSample> history;
  bool recordHistory = true;
  double lastMaxDiv = 0.0;
  int lastPressureIters = 0;

  Impl(const CfdSettings& s, const GridSpec& gr);
  void buildGeometry();
  void classifyFaces();
  void computeInletProfiles();
  void computeWallDistance();
  void applyBoundaryValues();
  void facePorosity();
  void fluxes();
  void fillGhosts();
  void fillCellGhosts(std::vector<double>& a) const;
  void updateTurbulence(double dt);
  void initKEpsilon();
  KEpsilonPair inletKEpsilon() const;
  void solveKEpsilon(double dt);
  void assembleScalar(double sigma, double inletValue, double dt, const std::vector<double>& phiOld,
                      const std::vector<double>* reciprocalLinear);
  void sweepCells(std::vector<double>& phi, int colour);
  void checkTurbulence(const char* what) const;
  void eddyViscosityFromKEpsilon();
  void updateResistance();
  void assemble(int d, double dt, double uref);
  void relaxAndResidual(int d, double alpha, double& res, double& norm);
  void sweep(int d, int colour);
  void setOutletVelocities();
  double buildPressure(double dt, double& contNorm);
  void correct(double alphaP);
  void distributeSource();
  struct IterStats {
    double mom = 0, cont = 0;
    int pIters = 0;
  };
  IterStats iterate(double alphaU, double alphaP, double dt);
  void checkFinite(const char* what) const;
  void checkSpeed(const char* what) const;
  template <class Bad, class What>
  void failOnFace(Bad bad, What what) const;
  [[noreturn]] void numericalFailure(const std::string& field, int i, int j, int k,
                                     const std::string& what) const;
  double maxDivergence() const;
  double interpFace(int d, const Vec3& x) const;
  double interpCell(const std::vector<double>& a, const Vec3& x) const;
  bool isFluid(int i, int j, int k) const {
    return !solid[static_cast<std::size_t>(Lc.idx(i, j, k))];
  }
  std::size_t gidx(int i, int j, int k) const { return grid.index(i, j, k); }
  void setCellDiameters(const char* field, const std::vector<double>& d, std::vector<double>& into);
};

FlowSolver::Impl::Impl(const CfdSettings& s, const GridSpec& gr) : set(s), grid(gr) {
  for (int d = 0; d < 3; ++d) {
    if (gr.counts[static_cast<std::size_t>(d)] < 1)
      throw configError(fmt() << "cfd grid: counts[" << d << "] = "
                              << gr.counts[static_cast<std::size_t>(d)] << ", expected >= 1");
    if (!(gr.spacing[d] > 0.0))
      throw configError(fmt() << "cfd grid: spacing[" << d << "] = " << gr.spacing[d]
                              << ", expected > 0 m");
  }
  three = gr.counts[2] > 1;
  ndim = three ? 3 : 2;
  for (int d = 0; d < 3; ++d) h[static_cast<std::size_t>(d)] = gr.spacing[d];
  V = h[0] * h[1] * h[2];
  for (int d = 0; d < 3; ++d) A[static_cast<std::size_t>(d)] = V / h[static_cast<std::size_t>(d)];
  rho = set.density;
  nu = set.viscosity / set.density;
  conv = &findConvectionScheme(set.convectionScheme);
  psolver = makePressureSolver(set.pressureSolver);
  turb = makeTurbulenceModel(set.turbulenceModel);
  keps = turb->solvesTransport();
  if (!(set.velocityRelaxation > 0.0 && set.velocityRelaxation <= 1.0))
    throw configError(fmt() << "cfd relaxation.velocity = " << set.velocityRelaxation
                            << ", expected in (0, 1]");

  Lc.init(gr.counts, three);
  for (int d = 0; d < 3; ++d) {
    auto n = gr.counts;
    n[static_cast<std::size_t>(d)] += 1;
    Lf[static_cast<std::size_t>(d)].init(n, three);
    const std::size_t sz = Lf[static_cast<std::size_t>(d)].size;
    for (auto* v : {&u[d], &uOld[d], &F[d], &epsF[d], &epsFOld[d], &aP[d], &b[d], &dco[d], &src[d],
                    &srcBeta[d], &unitInlet[d]})
      v->assign(sz, 0.0);
    outletGain[static_cast<std::size_t>(d)].assign(sz, 1.0);
    for (auto& a : nb[static_cast<std::size_t>(d)]) a.assign(sz, 0.0);
    ftype[static_cast<std::size_t>(d)].assign(sz, Fixed);
    solidInt[static_cast<std::size_t>(d)].assign(sz, 0);
  }
  for (auto* v : {&p, &eps, &epsOld, &epsTarget, &nuEff, &nut, &kTurb, &grainD, &partD, &Kres,
                  &wallDist, &strain})
    v->assign(Lc.size, 0.0);
  if (keps) {
    for (auto* v : {&dissip, &kOld, &dissOld, &tAp, &tB, &prodK, &epsWall, &srcPk, &srcPe})
      v->assign(Lc.size, 0.0);
    for (auto& a : tNb) a.assign(Lc.size, 0.0);
    wallCell.assign(Lc.size, 0);
  }
  solidVel.assign(Lc.size, Vec3::Zero());
  cellSource.assign(grid.cellCount(), Vec3::Zero());
  cellBeta.assign(grid.cellCount(), 0.0);
  solid.assign(Lc.size, 0);
  std::fill(nuEff.begin(), nuEff.end(), nu);
  ps.resize(gr.counts);
  pc.assign(ps.size, 0.0);

  buildGeometry();
  classifyFaces();
  computeInletProfiles();
  computeWallDistance();
  facePorosity();
  epsOld = eps;
  epsTarget = eps;
  epsFOld = epsF;
  fillCellGhosts(eps);
  applyBoundaryValues();
  fluxes();
}

void FlowSolver::Impl::buildGeometry() {
  const auto& n = grid.counts;
  std::fill(eps.begin(), eps.end(), 1.0);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Vec3 c = grid.cellCentre(i, j, k);
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        bool s = false;
        for (const auto& bx : set.boxes)
          if ((c.array() >= bx.min.array()).all() && (c.array() <= bx.max.array()).all()) s = true;
        for (const auto& pr : set.prisms) {
          const double sc = pr.scaleAt(c.x());
          if (sc <= 0.0) continue;
          // Point in the triangle scaled by sc about (0, 0), by signs of the edge cross products.
          const auto& P = pr.yz;
          auto cross = [&](int a, int bb) {
            const auto& pa = P[static_cast<std::size_t>(a)];
            const auto& pb = P[static_cast<std::size_t>(bb)];
            return sc * (pb[0] - pa[0]) * (c.z() - sc * pa[1]) -
                   sc * (pb[1] - pa[1]) * (c.y() - sc * pa[0]);
          };
          const double c0 = cross(0, 1), c1 = cross(1, 2), c2 = cross(2, 0);
          if ((c0 >= 0 && c1 >= 0 && c2 >= 0) || (c0 <= 0 && c1 <= 0 && c2 <= 0)) s = true;
        }
        for (const auto& z : set.porousZones)
          if ((c.array() >= z.min.array()).all() && (c.array() <= z.max.array()).all()) {
            eps[q] = z.porosity;
            grainD[q] = z.grainDiameter;
          }
        if (s) {
          solid[q] = 1;
          eps[q] = 0.0;
          grainD[q] = 0.0;
        }
      }
}

void FlowSolver::Impl::classifyFaces() {
  hasOutlet = false;
  for (int d = 0; d < 3; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const Layout& L = Lf[ud];
    if (d == 2 && !three) continue;  // w does not exist in 2D: all faces fixed at 0
    for (int k = 0; k < L.n[2]; ++k)
      for (int j = 0; j < L.n[1]; ++j)
        for (int i = 0; i < L.n[0]; ++i) {
          const long f = L.idx(i, j, k);
          std::array<int, 3> c{i, j, k};
          const int id = c[ud];
          const bool lowB = id == 0, highB = id == L.n[ud] - 1;
          // Adjacent cells.
          std::array<int, 3> cm = c;
          cm[ud] -= 1;
          const bool mSolid = lowB ? true : !isFluid(cm[0], cm[1], cm[2]);
          const bool pSolid = highB ? true : !isFluid(c[0], c[1], c[2]);
          const bool mIn = !lowB, pIn = !highB;
          const bool mFluid = mIn && !mSolid, pFluid = pIn && !pSolid;
          std::uint8_t t = Fixed;
          if (mFluid && pFluid) {
            t = Unknown;
          } else if ((lowB && pFluid) || (highB && mFluid)) {
            const auto& bc = set.boundary[static_cast<std::size_t>(2 * d + (highB ? 1 : 0))];
            if (bc.type == BoundaryType::Outlet) {
              t = OutletP;
              hasOutlet = true;
            } else if (bc.type == BoundaryType::Outflow) {
              t = Outflow;
            }
          }
          ftype[ud][static_cast<std::size_t>(f)] = t;
          // Solid-internal: no fluid cell on either side (the wall of a blocked region is half a
          // cell away from the neighbouring tangential face).
          solidInt[ud][static_cast<std::size_t>(f)] = (!mFluid && !pFluid) ? 1 : 0;
        }
  }
}

void FlowSolver::Impl::computeInletProfiles() {
  for (int face = 0; face < 6; ++face) {
    const auto& bc = set.boundary[static_cast<std::size_t>(face)];
    if (bc.type != BoundaryType::Inlet) continue;
    const int d = face / 2;
    if (d == 2 && !three) continue;
    const auto ud = static_cast<std::size_t>(d);
    const bool high = face % 2 == 1;
    const Layout& L = Lf[ud];
    const int ax = set.inlet.profileAxis;
    const double H = grid.spacing[ax] * grid.counts[static_cast<std::size_t>(ax)];
    double sum = 0.0;
    int count = 0;
    std::vector<std::pair<long, double>> vals;
    const int id = high ? L.n[ud] - 1 : 0;
    for (int k = 0; k < L.n[2]; ++k)
      for (int j = 0; j < L.n[1]; ++j)
        for (int i = 0; i < L.n[0]; ++i) {
          std::array<int, 3> c{i, j, k};
          if (c[ud] != id) continue;
          const long f = L.idx(i, j, k);
          std::array<int, 3> cell = c;
          if (high) cell[ud] -= 1;
          if (!isFluid(cell[0], cell[1], cell[2])) continue;
          double w = 1.0;
          if (ax != d) {
            const double sPos = (c[static_cast<std::size_t>(ax)] + 0.5) * grid.spacing[ax];
            const double eta = sPos / H;
            switch (set.inlet.profile) {
              case InletProfile::Uniform:
                w = 1.0;
                break;
              case InletProfile::PowerLaw:
                w = std::pow(eta, set.inlet.powerExponent);
                break;
              case InletProfile::Parabolic:
                w = eta * (1.0 - eta);
                break;
              case InletProfile::LogLaw: {
                const double ks = set.inlet.roughness > 0 ? set.inlet.roughness : 1e-3 * H;
                const double z0 = ks / 30.0;
                w = std::max(0.0, std::log(std::max(sPos, z0) / z0));
                break;
              }
            }
          }
          vals.emplace_back(f, w);
          sum += w;
          ++count;
        }
    const double mean = count > 0 ? sum / count : 1.0;
    const double sign = high ? -1.0 : 1.0;  // inward normal
    for (const auto& [f, w] : vals)
      unitInlet[ud][static_cast<std::size_t>(f)] = mean > 0 ? sign * w / mean : 0.0;
  }
}

void FlowSolver::Impl::computeWallDistance() {
  const auto& n = grid.counts;
  const double big = 1e300;
  std::fill(wallDist.begin(), wallDist.end(), big);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (solid[q]) {
          wallDist[q] = 0.0;
          continue;
        }
        const std::array<int, 3> c{i, j, k};
        double dmin = big;
        for (int face = 0; face < 2 * ndim; ++face) {
          if (set.boundary[static_cast<std::size_t>(face)].type != BoundaryType::Wall) continue;
          const int d = face / 2;
          const auto ud = static_cast<std::size_t>(d);
          const double pos = (c[ud] + 0.5) * h[ud];
          const double dist = (face % 2 == 0) ? pos : n[ud] * h[ud] - pos;
          dmin = std::min(dmin, dist);
        }
        wallDist[q] = dmin;
      }
  // Solid cells: propagate distances (chamfer sweeps), a cell next to a solid is h/2 away.
  bool anySolid = std::any_of(solid.begin(), solid.end(), [](std::uint8_t v) { return v != 0; });
  if (anySolid) {
    for (int sweepNo = 0; sweepNo < 4; ++sweepNo) {
      const bool fwd = sweepNo % 2 == 0;
      for (int kk = 0; kk < n[2]; ++kk)
        for (int jj = 0; jj < n[1]; ++jj)
          for (int ii = 0; ii < n[0]; ++ii) {
            const int i = fwd ? ii : n[0] - 1 - ii, j = fwd ? jj : n[1] - 1 - jj,
                      k = fwd ? kk : n[2] - 1 - kk;
            const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
            if (solid[q]) continue;
            const std::array<int, 3> c{i, j, k};
            for (int d = 0; d < ndim; ++d) {
              const auto ud = static_cast<std::size_t>(d);
              for (int sgn = -1; sgn <= 1; sgn += 2) {
                std::array<int, 3> m = c;
                m[ud] += sgn;
                if (m[ud] < 0 || m[ud] >= n[ud]) continue;
                const auto qm = static_cast<std::size_t>(Lc.idx(m[0], m[1], m[2]));
                const double cand = solid[qm] ? 0.5 * h[ud] : wallDist[qm] + h[ud];
                wallDist[q] = std::min(wallDist[q], cand);
              }
            }
          }
    }
  }
  double maxD = 0.0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (wallDist[q] >= big) wallDist[q] = 1e3;  // no walls at all
        maxD = std::max(maxD, wallDist[q]);
      }
  delta = set.mixingLengthDelta > 0 ? set.mixingLengthDelta
                                    : maxD + 0.5 * *std::min_element(h.begin(), h.begin() + ndim);
}

// Fixed normal velocities on boundary faces (inlet profile, walls = 0).
void FlowSolver::Impl::applyBoundaryValues() {
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const Layout& L = Lf[ud];
    for (int side = 0; side < 2; ++side) {
      const auto& bc = set.boundary[static_cast<std::size_t>(2 * d + side)];
      if (bc.type != BoundaryType::Inlet) continue;
      const int id = side == 0 ? 0 : L.n[ud] - 1;
      for (int k = 0; k < L.n[2]; ++k)
        for (int j = 0; j < L.n[1]; ++j)
          for (int i = 0; i < L.n[0]; ++i) {
            std::array<int, 3> c{i, j, k};
            if (c[ud] != id) continue;
            const auto f = static_cast<std::size_t>(L.idx(i, j, k));
            if (ftype[ud][f] == Fixed) u[ud][f] = Uin * unitInlet[ud][f];
          }
    }
  }
}

void FlowSolver::Impl::fillCellGhosts(std::vector<double>& a) const {
  const auto& n = grid.counts;
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const int o1 = (d + 1) % 3, o2 = (d + 2) % 3;
    const auto uo1 = static_cast<std::size_t>(o1), uo2 = static_cast<std::size_t>(o2);
    for (int b2 = 0; b2 < n[uo2]; ++b2)
      for (int b1 = 0; b1 < n[uo1]; ++b1) {
        std::array<int, 3> c{};
        c[uo1] = b1;
        c[uo2] = b2;
        for (int m = 1; m <= 2; ++m) {
          auto cl = c, cg = c, ch = c, cgh = c;
          cl[ud] = 0;
          cg[ud] = -m;
          ch[ud] = n[ud] - 1;
          cgh[ud] = n[ud] - 1 + m;
          a[static_cast<std::size_t>(Lc.idx(cg[0], cg[1], cg[2]))] =
              a[static_cast<std::size_t>(Lc.idx(cl[0], cl[1], cl[2]))];
          a[static_cast<std::size_t>(Lc.idx(cgh[0], cgh[1], cgh[2]))] =
              a[static_cast<std::size_t>(Lc.idx(ch[0], ch[1], ch[2]))];
        }
      }
  }
}

void FlowSolver::Impl::facePorosity() {
  for (int d = 0; d < 3; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const Layout& L = Lf[ud];
    std::fill(epsF[ud].begin(), epsF[ud].end(), 0.0);
    if (d == 2 && !three) continue;
    for (int k = 0; k < L.n[2]; ++k)
      for (int j = 0; j < L.n[1]; ++j)
        for (int i = 0; i < L.n[0]; ++i) {
          std::array<int, 3> c{i, j, k};
          const auto f = static_cast<std::size_t>(L.idx(i, j, k));
          const int id = c[ud];
          auto cm = c;
          cm[ud] -= 1;
          const bool lowB = id == 0, highB = id == L.n[ud] - 1;
          double e = 0.0;
          if (lowB) {
            const auto q = static_cast<std::size_t>(Lc.idx(c[0], c[1], c[2]));
            e = solid[q] ? 0.0 : eps[q];
          } else if (highB) {
            const auto q = static_cast<std::size_t>(Lc.idx(cm[0], cm[1], cm[2]));
            e = solid[q] ? 0.0 : eps[q];
          } else {
            const auto q1 = static_cast<std::size_t>(Lc.idx(cm[0], cm[1], cm[2]));
            const auto q2 = static_cast<std::size_t>(Lc.idx(c[0], c[1], c[2]));
            e = (solid[q1] || solid[q2]) ? 0.0 : 0.5 * (eps[q1] + eps[q2]);
          }
          epsF[ud][f] = e;
        }
    // Tangential ghosts: copy (used in edge averages of the porosity).
    for (int e2 = 0; e2 < ndim; ++e2) {
      if (e2 == d) continue;
      const auto ue = static_cast<std::size_t>(e2);
      const int o = 3 - d - e2;
      const auto uo = static_cast<std::size_t>(o);
      for (int b2 = 0; b2 < L.n[uo]; ++b2)
        for (int b1 = 0; b1 < L.n[ud]; ++b1) {
          std::array<int, 3> c{};
          c[ud] = b1;
          c[uo] = b2;
          for (int m = 1; m <= 2; ++m) {
            auto lo = c, lg = c, hi = c, hg = c;
            lo[ue] = 0;
            lg[ue] = -m;
            hi[ue] = L.n[ue] - 1;
            hg[ue] = L.n[ue] - 1 + m;
            epsF[ud][static_cast<std::size_t>(L.idx(lg[0], lg[1], lg[2]))] =
                epsF[ud][static_cast<std::size_t>(L.idx(lo[0], lo[1], lo[2]))];
            epsF[ud][static_cast<std::size_t>(L.idx(hg[0], hg[1], hg[2]))] =
                epsF[ud][static_cast<std::size_t>(L.idx(hi[0], hi[1], hi[2]))];
          }
        }
    }
  }
}

void FlowSolver::Impl::fluxes() {
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const double a = A[ud];
    const auto& uu = u[ud];
    const auto& ee = epsF[ud];
    auto& ff = F[ud];
#pragma omp parallel for schedule(static) if (detail::parallelWorth(Lc.size))
    for (std::size_t f = 0; f < ff.size(); ++f) ff[f] = ee[f] * uu[f] * a;
  }
}

// Ghost values of the face velocities for the high-order stencils and the implicit folding.
void FlowSolver::Impl::fillGhosts() {
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const Layout& L = Lf[ud];
    auto& uu = u[ud];
    for (int e = 0; e < ndim; ++e) {
      const auto ue = static_cast<std::size_t>(e);
      // Loop over the two other directions of layout L.
      const int o1 = (e + 1) % 3, o2 = (e + 2) % 3;
      const auto uo1 = static_cast<std::size_t>(o1), uo2 = static_cast<std::size_t>(o2);
      double alphaLo = 1, betaLo = 0, alphaHi = 1, betaHi = 0;
      if (e != d) {
        for (int side = 0; side < 2; ++side) {
          const auto& bc = set.boundary[static_cast<std::size_t>(2 * e + side)];
          double al = 1, be = 0;
          if (bc.type == BoundaryType::Wall) {
            al = -1;
            be = 2.0 * bc.wallVelocity[d];
          } else if (bc.type == BoundaryType::Inlet) {
            al = -1;
            be = 0;
          }
          (side == 0 ? alphaLo : alphaHi) = al;
          (side == 0 ? betaLo : betaHi) = be;
        }
      }
      for (int b2 = 0; b2 < L.n[uo2]; ++b2)
        for (int b1 = 0; b1 < L.n[uo1]; ++b1) {
          std::array<int, 3> c{};
          c[uo1] = b1;
          c[uo2] = b2;
          auto at = [&](int x) {
            auto cc = c;
            cc[ue] = x;
            return static_cast<std::size_t>(L.idx(cc[0], cc[1], cc[2]));
          };
          const int n = L.n[ue];
          for (int m = 1; m <= 2; ++m) {
            if (e == d) {
              uu[at(-m)] = 2.0 * uu[at(0)] - uu[at(std::min(m, n - 1))];
              uu[at(n - 1 + m)] = 2.0 * uu[at(n - 1)] - uu[at(std::max(n - 1 - m, 0))];
            } else {
              uu[at(-m)] = alphaLo * uu[at(std::min(m - 1, n - 1))] + betaLo;
              uu[at(n - 1 + m)] = alphaHi * uu[at(std::max(n - m, 0))] + betaHi;
            }
          }
        }
    }
  }
}

void FlowSolver::Impl::updateTurbulence(double dt) {
  if (set.turbulenceModel == "laminar") return;
  const auto& n = grid.counts;
  // Cell-centred velocity gradient from the staggered fields (central differences of the
  // cell-centred interpolants; normal derivatives directly from the faces).
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (solid[q]) {
          strain[q] = 0.0;
          continue;
        }
        double G[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
        for (int d = 0; d < ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const Layout& L = Lf[ud];
          const long f = L.idx(i, j, k);
          const auto& uu = u[ud];
          for (int e = 0; e < ndim; ++e) {
            const auto ue = static_cast<std::size_t>(e);
            const long s = L.s[ue];
            if (e == d) {
              G[d][e] =
                  (uu[static_cast<std::size_t>(f + s)] - uu[static_cast<std::size_t>(f)]) / h[ue];
            } else {
              const double up = 0.5 * (uu[static_cast<std::size_t>(f + s)] +
                                       uu[static_cast<std::size_t>(f + s + L.s[ud])]);
              const double um = 0.5 * (uu[static_cast<std::size_t>(f - s)] +
                                       uu[static_cast<std::size_t>(f - s + L.s[ud])]);
              G[d][e] = (up - um) / (2.0 * h[ue]);
            }
          }
        }
        double s2 = 0.0;
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < 3; ++c) {
            const double sij = 0.5 * (G[a][c] + G[c][a]);
            s2 += 2.0 * sij * sij;
          }
        strain[q] = std::sqrt(s2);
      }
  TurbulenceInputs in;
  in.strainRate = &strain;
  in.wallDistance = &wallDist;
  in.kappa = set.kappa;
  in.delta = delta;
  in.cmu = set.cmu;
  if (keps) {
    solveKEpsilon(dt);
    in.dissipation = &dissip;
  }
  turb->update(in, nut, kTurb);
#pragma omp parallel for schedule(static) if (detail::parallelWorth(Lc.size))
  for (std::size_t q = 0; q < Lc.size; ++q) nuEff[q] = solid[q] ? nu : nu + nut[q];
  fillCellGhosts(nuEff);
}

void FlowSolver::Impl::updateResistance() {
  const auto& n = grid.counts;
  const double mu = set.viscosity;
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (solid[q] || grainD[q] <= 0.0 || eps[q] >= 1.0) {
          Kres[q] = 0.0;
          continue;
        }
        Vec3 uc(0, 0, 0);
        for (int d = 0; d < ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const long f = Lf[ud].idx(i, j, k);
          uc[d] = 0.5 * (u[ud][static_cast<std::size_t>(f)] +
                         u[ud][static_cast<std::size_t>(f + Lf[ud].s[ud])]);
        }
        const double e = eps[q];
        const double Usup = e * (uc - solidVel[q]).norm();
        // Ergun beta (Pa s/m^2); the face force R = -eps_f^2 beta_f (u - u_s) reproduces
        // dP/L = beta U with the -eps grad p term (docs/cfd.md).
        Kres[q] = ergunCoefficient(e, grainD[q], rho, mu, Usup);
      }
}

// ------------------------------------------------------------------------ k-epsilon transport
// Standard k-epsilon (Launder & Spalding 1974) in the porosity-weighted form of Nakayama &
// Kuwahara (1999), phi = k or eps, eps_f the porosity, u the interstitial velocity:
//   d(eps_f phi)/dt + div(eps_f u phi) = div(eps_f (nu + nu_t/sigma) grad phi) + eps_f S_phi
//   S_k   = P_k - eps + eps_inf,   S_eps = (eps/k)(C1 P_k - C2 eps) + C2 eps_inf^2 / k_inf,
// P_k = nu_t |S|^2. Finite volumes on the cell centres: implicit first-order upwind convection
// (bounded), central diffusion, implicit Euler in the continuity-subtracted form (like the
// momentum equations), destruction terms linearised implicitly (S_P = eps/k, C2 eps/k), so every
// row is an M-matrix row with a non-negative right-hand side: k, eps >= 0 by construction.

KEpsilonPair FlowSolver::Impl::inletKEpsilon() const {
  const int ax = set.inlet.profileAxis;
  const double depth = grid.spacing[ax] * grid.counts[static_cast<std::size_t>(ax)];
  const double l = set.inletTurbulenceLength > 0.0 ? set.inletTurbulenceLength : 0.07 * depth;
  return inletTurbulence(std::abs(Uin), set.inletTurbulenceIntensity, l, set.cmu);
}

void FlowSolver::Impl::initKEpsilon() {
  // Initial field: the inlet values; with the flow stopped those of the largest face speed.
  KEpsilonPair init = inletKEpsilon();
  if (Uin == 0.0) {
    double U = 0.0;
    for (int d = 0; d < ndim; ++d)
      for (double v : u[static_cast<std::size_t>(d)]) U = std::max(U, std::abs(v));
    const int ax = set.inlet.profileAxis;
    const double depth = grid.spacing[ax] * grid.counts[static_cast<std::size_t>(ax)];
    const double l = set.inletTurbulenceLength > 0.0 ? set.inletTurbulenceLength : 0.07 * depth;
    init = inletTurbulence(U, set.inletTurbulenceIntensity, l, set.cmu);
  }
  const auto& n = grid.counts;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        kTurb[q] = solid[q] ? 0.0 : init.k;
        dissip[q] = solid[q] ? 0.0 : init.eps;
      }
  kOld = kTurb;
  dissOld = dissip;
  turbInit = true;
}

void FlowSolver::Impl::eddyViscosityFromKEpsilon() {
  const auto& n = grid.counts;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        nut[q] = solid[q] ? 0.0 : kEpsilonEddyViscosity(kTurb[q], dissip[q], set.cmu);
        nuEff[q] = nu + nut[q];
      }
  fillCellGhosts(nuEff);
}

// Convection, diffusion and time terms of a cell-centred scalar (k or eps) into tAp, tB, tNb.
// Faces: interior (a_nb = D + max(-F_out, 0)); inlet (Dirichlet inletValue half a cell away);
// outlet/outflow zero gradient; wall, free-slip, symmetry and blocked neighbours zero flux (the
// wall functions act through the sources); z faces of a 2D run carry nothing.
//
// reciprocalLinear (the eps equation): the face gradient is taken with 1/phi varying linearly
// between the cell centres, i.e. the diffusion coefficient is scaled by 4 phi_P phi_N /
// (phi_P + phi_N)^2 (<= 1, -> 1 on smooth fields). eps ~ 1/y in the log layer, so the linear
// difference overestimates the flux out of the wall-function cell by 4/3 on any grid (and by
// 1.07, 1.03, ... further up), which lowered the fitted kappa to 0.34; the reciprocal form is
// exact in the log layer (docs/cfd.md).
void FlowSolver::Impl::assembleScalar(double sigma, double inletValue, double dt,
                                      const std::vector<double>& phiOld,
                                      const std::vector<double>* reciprocalLinear) {
  const auto& n = grid.counts;
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        for (auto& a : tNb) a[q] = 0.0;
        if (solid[q]) {
          tAp[q] = 1.0;
          tB[q] = 0.0;
          continue;
        }
        const std::array<int, 3> c{i, j, k};
        const double gP = nu + nut[q] / sigma;
        double a0 = 0.0, b0 = 0.0;
        for (int d = 0; d < ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const Layout& L = Lf[ud];
          const long fm = L.idx(i, j, k);
          for (int side = 0; side < 2; ++side) {
            const auto f = static_cast<std::size_t>(side == 1 ? fm + L.s[ud] : fm);
            const double Fout = side == 1 ? F[ud][f] : -F[ud][f];
            const bool atB = side == 1 ? c[ud] == n[ud] - 1 : c[ud] == 0;
            if (atB) {
              const auto& bc = set.boundary[2 * ud + static_cast<std::size_t>(side)];
              if (bc.type == BoundaryType::Inlet) {
                const double a = epsF[ud][f] * gP * A[ud] / (0.5 * h[ud]) + std::max(-Fout, 0.0);
                a0 += a;
                b0 += a * inletValue;
              }
              continue;
            }
            const auto qn =
                static_cast<std::size_t>(static_cast<long>(q) + (side == 1 ? Lc.s[ud] : -Lc.s[ud]));
            if (solid[qn]) continue;
            double g = 0.5 * (gP + nu + nut[qn] / sigma);
            if (reciprocalLinear) {
              const double pP = std::max((*reciprocalLinear)[q], kKEpsilonMinEps);
              const double pN = std::max((*reciprocalLinear)[qn], kKEpsilonMinEps);
              g *= 4.0 * pP * pN / ((pP + pN) * (pP + pN));
            }
            const double a = epsF[ud][f] * g * A[ud] / h[ud] + std::max(-Fout, 0.0);
            tNb[2 * ud + static_cast<std::size_t>(side)][q] = a;
            a0 += a;
          }
        }
        if (dt > 0.0) {
          const double at = V * epsOld[q] / dt;
          a0 += at;
          b0 += at * phiOld[q];
        }
        tAp[q] = a0;
        tB[q] = b0;
      }
}

void FlowSolver::Impl::sweepCells(std::vector<double>& phi, int colour) {
  const auto& n = grid.counts;
  double* x = phi.data();
  const double* ap = tAp.data();
  const double* bb = tB.data();
  const double *w = tNb[0].data(), *ea = tNb[1].data(), *so = tNb[2].data(), *no = tNb[3].data(),
               *bo = tNb[4].data(), *to = tNb[5].data();
  const long sy = Lc.s[1], sz = Lc.s[2];
  const bool th = three;
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j) {
      const long base = Lc.idx(0, j, k);
      for (int i = (j + k + colour) & 1; i < n[0]; i += 2) {
        const long q = base + i;
        double s =
            bb[q] + w[q] * x[q - 1] + ea[q] * x[q + 1] + so[q] * x[q - sy] + no[q] * x[q + sy];
        if (th) s += bo[q] * x[q - sz] + to[q] * x[q + sz];
        x[q] = s / ap[q];
      }
    }
}

void FlowSolver::Impl::checkTurbulence(const char* what) const {
  const auto& n = grid.counts;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (solid[q]) continue;
        if (!(kTurb[q] >= 0.0) || !std::isfinite(kTurb[q]))
          numericalFailure(
              "turbulent-kinetic-energy", i, j, k,
              fmt() << "negative or non-finite value (" << kTurb[q] << " m^2/s^2) " << what);
        if (!(dissip[q] >= 0.0) || !std::isfinite(dissip[q]))
          numericalFailure(
              "dissipation-rate", i, j, k,
              fmt() << "negative or non-finite value (" << dissip[q] << " m^2/s^3) " << what);
      }
}

void FlowSolver::Impl::solveKEpsilon(double dt) {
  if (!turbInit) initKEpsilon();
  const auto& n = grid.counts;
  const double cmu = set.cmu, kap = set.kappa, c1 = set.keC1, c2 = set.keC2;
  const double alpha = dt > 0.0 ? 1.0 : set.turbulenceRelaxation;
  const KEpsilonPair inl = inletKEpsilon();
  eddyViscosityFromKEpsilon();
  // Sources per unit fluid volume: production prodK (interior nu_t |S|^2, wall cells the wall
  // function), the fixed eps of the wall cells (epsWall), the porous sources srcPk, srcPe
  // (Nakayama & Kuwahara 1999).
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        wallCell[q] = 0;
        prodK[q] = 0.0;
        epsWall[q] = 0.0;
        srcPk[q] = 0.0;
        srcPe[q] = 0.0;
        if (solid[q]) continue;
        Vec3 uc(0, 0, 0);
        for (int d = 0; d < ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const long f = Lf[ud].idx(i, j, k);
          uc[d] = 0.5 * (u[ud][static_cast<std::size_t>(f)] +
                         u[ud][static_cast<std::size_t>(f + Lf[ud].s[ud])]);
        }
        const std::array<int, 3> c{i, j, k};
        const double kq = std::max(kTurb[q], kKEpsilonMinK);
        double Pw = 0.0, ew = 0.0;
        bool wall = false;
        for (int e = 0; e < ndim; ++e) {
          const auto ue = static_cast<std::size_t>(e);
          for (int side = 0; side < 2; ++side) {
            const bool atB = side == 1 ? c[ue] == n[ue] - 1 : c[ue] == 0;
            double ks = 0.0;
            Vec3 uw(0, 0, 0);
            if (atB) {
              const auto& bc = set.boundary[2 * ue + static_cast<std::size_t>(side)];
              if (bc.type != BoundaryType::Wall) continue;
              ks = bc.roughness;
              uw = bc.wallVelocity;
            } else {
              const auto qn = static_cast<std::size_t>(static_cast<long>(q) +
                                                       (side == 1 ? Lc.s[ue] : -Lc.s[ue]));
              if (!solid[qn]) continue;  // blocked neighbour: a smooth wall (as in momentum)
            }
            Vec3 rel = uc - uw;
            rel[e] = 0.0;
            const double Ut = rel.norm();
            const double yp = 0.5 * h[ue];
            const double us = wallFrictionVelocity(Ut, yp, ks, nu, kap);
            // The viscous sublayer by y* = C_mu^(1/4) k^(1/2) y_p / nu (Launder & Spalding
            // 1974; OpenFOAM's epsilonWallFunction), not by the velocity's y+: a stagnant cell
            // (a pocket of the core) with turbulence diffused into it has y+ -> 0, and the
            // sublayer's eps = 2 nu k / y_p^2 then made nu_t = C_mu k y_p^2 / (2 nu) ~ 1 m^2/s.
            const double ystar = std::pow(cmu, 0.25) * std::sqrt(kq) * yp / nu;
            if (ks <= 0.0 && ystar < 11.0) {
              ew = std::max(ew, 2.0 * nu * kq / (yp * yp));  // viscous sublayer: no production
            } else {
              const double tau = std::max(nu * Ut / yp, us * us);  // as the momentum wall law
              Pw += wallProduction(tau, kq, yp, cmu, kap);
              ew = std::max(ew, wallDissipation(kq, yp, cmu, kap));
            }
            wall = true;
          }
        }
        if (wall) {
          wallCell[q] = 1;
          prodK[q] = Pw;
          epsWall[q] = std::max(ew, kKEpsilonMinEps);
        } else {
          prodK[q] = nut[q] * strain[q] * strain[q];
        }
        // Grain diameter: a porous zone's, else the DEM particles' in this cell.
        const double D = grainD[q] > 0.0 ? grainD[q] : partD[q];
        if (D > 0.0 && eps[q] < 1.0) {
          const double ud = eps[q] * (uc - solidVel[q]).norm();  // Darcian speed
          const KEpsilonPair lim = porousTurbulenceLimit(eps[q], ud, D);
          srcPk[q] = lim.eps;
          srcPe[q] = lim.k > 0.0 ? c2 * lim.eps * lim.eps / lim.k : 0.0;
        }
      }
  const int sweeps = std::max(2, set.momentumSweeps);
  // k equation.
  assembleScalar(set.keSigmaK, inl.k, dt, kOld, nullptr);
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (solid[q]) continue;
        const double w = eps[q] * V;
        const double kq = std::max(kTurb[q], kKEpsilonMinK);
        const double eq = std::max(dissip[q], kKEpsilonMinEps);
        tAp[q] += w * eq / kq;
        tB[q] += w * (prodK[q] + srcPk[q]);
        const double apr = tAp[q] / alpha;
        tB[q] += (apr - tAp[q]) * kTurb[q];
        tAp[q] = apr;
      }
  for (int s = 0; s < sweeps; ++s) {
    sweepCells(kTurb, 0);
    sweepCells(kTurb, 1);
    sweepCells(kTurb, 1);
    sweepCells(kTurb, 0);
  }
  checkTurbulence("after the k solve");
  for (std::size_t q = 0; q < Lc.size; ++q)
    if (!solid[q]) kTurb[q] = std::max(kTurb[q], kKEpsilonMinK);
  // eps equation (wall cells: local equilibrium value, fixed).
  assembleScalar(set.keSigmaEps, inl.eps, dt, dissOld, &dissip);
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto q = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (solid[q]) continue;
        if (wallCell[q]) {
          for (auto& a : tNb) a[q] = 0.0;
          tAp[q] = 1.0;
          tB[q] = epsWall[q];
          continue;
        }
        const double w = eps[q] * V;
        const double kq = std::max(kTurb[q], kKEpsilonMinK);
        const double eq = std::max(dissip[q], kKEpsilonMinEps);
        tAp[q] += w * c2 * eq / kq;
        tB[q] += w * (c1 * prodK[q] * eq / kq + srcPe[q]);
        const double apr = tAp[q] / alpha;
        tB[q] += (apr - tAp[q]) * dissip[q];
        tAp[q] = apr;
      }
  for (int s = 0; s < sweeps; ++s) {
    sweepCells(dissip, 0);
    sweepCells(dissip, 1);
    sweepCells(dissip, 1);
    sweepCells(dissip, 0);
  }
  checkTurbulence("after the epsilon solve");
  for (std::size_t q = 0; q < Lc.size; ++q)
    if (!solid[q]) dissip[q] = std::max(dissip[q], kKEpsilonMinEps);
}

void FlowSolver::Impl::assemble(int d, double dt, double uref) {
  const double hmin = *std::min_element(h.begin(), h.begin() + ndim);
  const double pseudo =
      (dt <= 0.0 && set.steadyPseudoCourant > 0.0) ? uref / (set.steadyPseudoCourant * hmin) : 0.0;
  const auto ud = static_cast<std::size_t>(d);
  const Layout& L = Lf[ud];
  const auto& uu = u[ud];
  auto& ap = aP[ud];
  auto& bb = b[ud];
  auto& NB = nb[ud];
  const auto& ft = ftype[ud];
  const FaceValueFn ho = conv->faceValue;
  const bool wallFn = turb->usesWallFunctions();
  const auto& ncell = grid.counts;

#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < L.n[2]; ++k)
    for (int j = 0; j < L.n[1]; ++j) {
      for (int i = 0; i < L.n[0]; ++i) {
        const long f = L.idx(i, j, k);
        const auto uf = static_cast<std::size_t>(f);
        if (ft[uf] != Unknown) {
          ap[uf] = 1.0;
          bb[uf] = uu[uf];
          for (int m = 0; m < 6; ++m) NB[static_cast<std::size_t>(m)][uf] = 0.0;
          continue;
        }
        const std::array<int, 3> c{i, j, k};
        const long cp = Lc.idx(i, j, k);
        const long cm = cp - Lc.s[ud];
        const auto ucp = static_cast<std::size_t>(cp), ucm = static_cast<std::size_t>(cm);
        double a0 = 0.0, rhs = 0.0;
        auto U = [&](long x) { return uu[static_cast<std::size_t>(x)]; };
        for (int e = 0; e < ndim; ++e) {
          const auto ue = static_cast<std::size_t>(e);
          const long se = L.s[ue];
          const double Ae = A[ue], he = h[ue];
          if (e == d) {
            const auto& Fd = F[ud];
            const double Fp = 0.5 * (Fd[uf] + Fd[static_cast<std::size_t>(f + se)]);
            const double Fm = 0.5 * (Fd[static_cast<std::size_t>(f - se)] + Fd[uf]);
            const double Dp = nuEff[ucp] * eps[ucp] * Ae / he;
            const double Dm = nuEff[ucm] * eps[ucm] * Ae / he;
            const double ae = Dp + std::max(-Fp, 0.0), aw = Dm + std::max(Fm, 0.0);
            NB[2 * ue + 1][uf] = ae;
            NB[2 * ue][uf] = aw;
            a0 += ae + aw;
            if (ho) {
              if (Fp >= 0)
                rhs -= Fp * (ho(U(f - se), U(f), U(f + se)) - U(f));
              else
                rhs -= Fp * (ho(U(f + 2 * se), U(f + se), U(f)) - U(f + se));
              if (Fm >= 0)
                rhs += Fm * (ho(U(f - 2 * se), U(f - se), U(f)) - U(f - se));
              else
                rhs += Fm * (ho(U(f + se), U(f), U(f - se)) - U(f));
            }
          } else {
            const Layout& Le = Lf[ue];
            const auto& Fe = F[ue];
            auto cmc = c;
            cmc[ud] -= 1;
            const long fem = Le.idx(cmc[0], cmc[1], cmc[2]);
            const long fep = Le.idx(c[0], c[1], c[2]);
            const long sEe = Le.s[ue];
            const double Fp = 0.5 * (Fe[static_cast<std::size_t>(fem + sEe)] +
                                     Fe[static_cast<std::size_t>(fep + sEe)]);
            const double Fm =
                0.5 * (Fe[static_cast<std::size_t>(fem)] + Fe[static_cast<std::size_t>(fep)]);
            const long sc = Lc.s[ue];
            for (int side = 0; side < 2; ++side) {
              const bool plus = side == 1;
              const double Fs = plus ? Fp : Fm;
              const long off = plus ? se : -se;
              const long csh = plus ? sc : -sc;
              const double nuEdge =
                  0.25 * (nuEff[ucm] + nuEff[ucp] + nuEff[static_cast<std::size_t>(cm + csh)] +
                          nuEff[static_cast<std::size_t>(cp + csh)]);
              const bool atBoundary = plus ? (c[ue] == ncell[ue] - 1) : (c[ue] == 0);
              const double inflow = plus ? std::max(-Fs, 0.0) : std::max(Fs, 0.0);
              const std::size_t slot = 2 * ue + (plus ? 1 : 0);
              if (atBoundary || solidInt[ud][static_cast<std::size_t>(f + off)]) {
                NB[slot][uf] = 0.0;
                double alpha = -1.0, beta = 0.0;
                double ks = 0.0;
                bool isWall = true;
                if (atBoundary) {
                  const auto& bc = set.boundary[2 * ue + (plus ? 1 : 0)];
                  isWall = bc.type == BoundaryType::Wall;
                  ks = bc.roughness;
                  if (isWall)
                    beta = 2.0 * bc.wallVelocity[d];
                  else if (bc.type != BoundaryType::Inlet)
                    alpha = 1.0;
                }
                const double D = nuEdge * epsF[ud][uf] * Ae / he;
                if (isWall && wallFn) {
                  const double Uw = 0.5 * beta;
                  const double du = std::abs(U(f) - Uw);
                  const double us = wallFrictionVelocity(du, 0.5 * he, ks, nu, set.kappa);
                  const double Dw = du > 1e-12 ? std::max(2.0 * nu * epsF[ud][uf] * Ae / he,
                                                          epsF[ud][uf] * Ae * us * us / du)
                                               : 2.0 * nu * epsF[ud][uf] * Ae / he;
                  a0 += Dw;
                  rhs += Dw * Uw;
                } else {
                  a0 += D * (1.0 - alpha);
                  rhs += D * beta;
                }
                if (alpha < 0) {
                  a0 += inflow;
                  rhs += inflow * 0.5 * beta;
                }
              } else {
                const double epsEdge =
                    0.5 * (epsF[ud][uf] + epsF[ud][static_cast<std::size_t>(f + off)]);
                const double D = nuEdge * epsEdge * Ae / he;
                const double a = D + inflow;
                NB[slot][uf] = a;
                a0 += a;
                if (ho) {
                  if (plus) {
                    if (Fs >= 0)
                      rhs -= Fs * (ho(U(f - se), U(f), U(f + se)) - U(f));
                    else
                      rhs -= Fs * (ho(U(f + 2 * se), U(f + se), U(f)) - U(f + se));
                  } else {
                    if (Fs >= 0)
                      rhs += Fs * (ho(U(f - 2 * se), U(f - se), U(f)) - U(f - se));
                    else
                      rhs += Fs * (ho(U(f + se), U(f), U(f - se)) - U(f));
                  }
                }
              }
            }
          }
        }
        const double ef = epsF[ud][uf];
        if (dt > 0.0) {
          const double at = V * epsFOld[ud][uf] / dt;
          a0 += at;
          rhs += at * uOld[ud][uf];
        } else if (pseudo > 0.0) {
          const double at = V * ef * pseudo;
          a0 += at;
          rhs += at * uu[uf];
        }
        const double K = ef * ef * 0.5 * (Kres[ucm] + Kres[ucp]);
        if (K > 0.0) {
          const double ak = V * K / rho;
          a0 += ak;
          rhs += ak * 0.5 * (solidVel[ucm][d] + solidVel[ucp][d]);
        }
        rhs += src[ud][uf] / rho;
        // Semi-implicit drag reaction: the explicit source S = -beta (u* - v) was computed from the
        // velocity at the start of the step; -beta (u - u_start) makes it implicit in u.
        if (srcBeta[ud][uf] > 0.0) {
          const double ab = srcBeta[ud][uf] / rho;
          a0 += ab;
          rhs += ab * (dt > 0.0 ? uOld[ud][uf] : uu[uf]);
        }
        rhs -= ef * A[ud] * (p[ucp] - p[ucm]) / rho;
        ap[uf] = a0;
        bb[uf] = rhs;
      }
    }
}

void FlowSolver::Impl::relaxAndResidual(int d, double alpha, double& res, double& norm) {
  const auto ud = static_cast<std::size_t>(d);
  const Layout& L = Lf[ud];
  auto& uu = u[ud];
  auto& ap = aP[ud];
  auto& bb = b[ud];
  const auto& NB = nb[ud];
  const auto& ft = ftype[ud];
  // Row partial sums added in order afterwards: deterministic for reproducible restarts.
  const auto rows = static_cast<std::size_t>(L.n[1]) * static_cast<std::size_t>(L.n[2]);
  std::vector<double> rowR(rows, 0.0), rowN(rows, 0.0);
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < L.n[2]; ++k)
    for (int j = 0; j < L.n[1]; ++j) {
      double r = 0.0, nrm = 0.0;
      for (int i = 0; i < L.n[0]; ++i) {
        const auto f = static_cast<std::size_t>(L.idx(i, j, k));
        if (ft[f] != Unknown) continue;
        double s = bb[f] - ap[f] * uu[f];
        for (int e = 0; e < ndim; ++e) {
          const auto ue = static_cast<std::size_t>(e);
          const auto se = static_cast<std::size_t>(L.s[ue]);
          s += NB[2 * ue][f] * uu[f - se] + NB[2 * ue + 1][f] * uu[f + se];
        }
        r += std::abs(s);
        nrm += ap[f];
        const double apr = ap[f] / alpha;
        bb[f] += (apr - ap[f]) * uu[f];
        ap[f] = apr;
      }
      const auto row = static_cast<std::size_t>(j) +
                       static_cast<std::size_t>(L.n[1]) * static_cast<std::size_t>(k);
      rowR[row] = r;
      rowN[row] = nrm;
    }
  res = 0.0;
  norm = 0.0;
  for (std::size_t q = 0; q < rows; ++q) {
    res += rowR[q];
    norm += rowN[q];
  }
}

void FlowSolver::Impl::sweep(int d, int colour) {
  const auto ud = static_cast<std::size_t>(d);
  const Layout& L = Lf[ud];
  double* uu = u[ud].data();
  const double* ap = aP[ud].data();
  const double* bb = b[ud].data();
  const double *w = nb[ud][0].data(), *ea = nb[ud][1].data(), *so = nb[ud][2].data(),
               *no = nb[ud][3].data(), *bo = nb[ud][4].data(), *to = nb[ud][5].data();
  const std::uint8_t* ft = ftype[ud].data();
  const long sy = L.s[1], sz = L.s[2];
  const bool th = three;
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < L.n[2]; ++k)
    for (int j = 0; j < L.n[1]; ++j) {
      const long base = L.idx(0, j, k);
      for (int i = (j + k + colour) & 1; i < L.n[0]; i += 2) {
        const long f = base + i;
        if (ft[f] != Unknown) continue;
        double s =
            bb[f] + w[f] * uu[f - 1] + ea[f] * uu[f + 1] + so[f] * uu[f - sy] + no[f] * uu[f + sy];
        if (th) s += bo[f] * uu[f - sz] + to[f] * uu[f + sz];
        uu[f] = s / ap[f];
      }
    }
}

void FlowSolver::Impl::setOutletVelocities() {
  double needed = 0.0, extrap = 0.0;
  bool anyOutflow = false;
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const Layout& L = Lf[ud];
    for (int side = 0; side < 2; ++side) {
      const int id = side == 0 ? 0 : L.n[ud] - 1;
      const long inward = side == 0 ? L.s[ud] : -L.s[ud];
      const double sgn = side == 0 ? 1.0 : -1.0;  // inflow positive
      for (int k = 0; k < L.n[2]; ++k)
        for (int j = 0; j < L.n[1]; ++j)
          for (int i = 0; i < L.n[0]; ++i) {
            std::array<int, 3> c{i, j, k};
            if (c[ud] != id) continue;
            const auto f = static_cast<std::size_t>(L.idx(i, j, k));
            const std::uint8_t t = ftype[ud][f];
            if (t == OutletP) {
              // Fixed pressure (OpenFOAM-like): zero-gradient pseudo-velocity u^ = u + d dp of
              // the adjacent interior face, plus the pressure drop over the half cell to the
              // boundary value, so the Dirichlet pressure enters the predictor.
              const auto fi = static_cast<std::size_t>(static_cast<long>(f) + inward);
              if (ftype[ud][fi] != Unknown || aP[ud][fi] <= 0.0) continue;
              std::array<int, 3> ci = c;  // interior cell next to the boundary
              if (side == 1) ci[ud] -= 1;
              const auto cIn = static_cast<std::size_t>(Lc.idx(ci[0], ci[1], ci[2]));
              const auto cNext = static_cast<std::size_t>(static_cast<long>(cIn) +
                                                          (side == 0 ? 1 : -1) * Lc.s[ud]);
              const double dpi = side == 0 ? p[cNext] - p[cIn] : p[cIn] - p[cNext];
              const double uhat = u[ud][fi] + epsF[ud][fi] * A[ud] * dpi / (rho * aP[ud][fi]);
              const auto& bc = set.boundary[static_cast<std::size_t>(2 * d + side)];
              const double dpb = side == 0 ? p[cIn] - bc.pressure : bc.pressure - p[cIn];
              const double un = uhat - 2.0 * epsF[ud][f] * A[ud] * dpb / (rho * aP[ud][fi]);
              // Outward velocity w; inflow (w < 0) with a total pressure: the face pressure is
              // p_b - rho w^2 / 2, so w = w0 + g w^2 with g = eps A / a_P, solved exactly
              // (w = 2 w0 / (1 + sqrt(1 - 4 g w0)), the root that tends to w0 as g -> 0).
              const double w0 = side == 1 ? un : -un;
              double w = w0, gain = 1.0;
              if (w0 < 0.0 && bc.backflowTotalPressure) {
                const double g = epsF[ud][f] * A[ud] / aP[ud][fi];
                w = 2.0 * w0 / (1.0 + std::sqrt(1.0 - 4.0 * g * w0));
                gain = 1.0 / (1.0 - 2.0 * g * w);
              }
              outletGain[ud][f] = gain;
              u[ud][f] = side == 1 ? w : -w;
            } else if (t == Outflow) {
              const double ui = u[ud][static_cast<std::size_t>(static_cast<long>(f) + inward)];
              u[ud][f] = ui;
              anyOutflow = true;
              extrap -= sgn * epsF[ud][f] * ui * A[ud];
            } else {
              needed += sgn * epsF[ud][f] * u[ud][f] * A[ud];
            }
          }
    }
  }
  if (!anyOutflow || hasOutlet) return;
  // Outflow faces carry what enters (minus the storage of a changing porosity).
  if (lastDt > 0.0) {
    double stor = 0.0;
    for (std::size_t q = 0; q < Lc.size; ++q) stor += (eps[q] - epsOld[q]) * V / lastDt;
    needed -= stor;
  }
  const double scale = std::abs(extrap) > 1e-300 ? needed / extrap : 0.0;
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    for (std::size_t f = 0; f < u[ud].size(); ++f)
      if (ftype[ud][f] == Outflow) u[ud][f] *= scale;
  }
}

double FlowSolver::Impl::buildPressure(double dt, double& contNorm) {
  const auto& n = grid.counts;
  const bool simplec = set.simplec;
  // Pressure-correction coefficients of the faces.
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const Layout& L = Lf[ud];
    const auto& NB = nb[ud];
#pragma omp parallel for schedule(static) if (detail::parallelWorth(Lc.size))
    for (std::size_t f = 0; f < L.size; ++f) {
      const std::uint8_t t = ftype[ud][f];
      if (t == Unknown) {
        double a = aP[ud][f];
        if (simplec) {
          double s = 0.0;
          for (int m = 0; m < 2 * ndim; ++m) s += NB[static_cast<std::size_t>(m)][f];
          a = std::max(a - s, 1e-3 * a);
        }
        dco[ud][f] = epsF[ud][f] * A[ud] / a;
      } else {
        dco[ud][f] = 0.0;
      }
    }
    // Outlet faces: half-cell distance to the Dirichlet value; coefficient of the neighbour.
    for (std::size_t f = 0; f < L.size; ++f) {
      if (ftype[ud][f] != OutletP) continue;
      // Find the adjacent interior face on the inward side.
      const long fl = static_cast<long>(f);
      const long inwardLow = fl + L.s[ud], inwardHigh = fl - L.s[ud];
      // The predictor of the outlet face (setOutletVelocities) responds to the cell pressure
      // with A / a_P of the interior face; the correction uses the same coefficient.
      double dn = 0.0;
      for (long g : {inwardLow, inwardHigh}) {
        if (g < 0 || g >= static_cast<long>(L.size)) continue;
        if (ftype[ud][static_cast<std::size_t>(g)] == Unknown)
          dn = std::max(dn, A[ud] / aP[ud][static_cast<std::size_t>(g)]);
      }
      if (dn == 0.0) dn = h[ud] / (2.0 * nu);  // no interior neighbour: viscous estimate A/a
      dco[ud][f] = 2.0 * epsF[ud][f] * dn * outletGain[ud][f];
    }
  }
  ps.singular = !hasOutlet;
  const auto rows = static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(n[2]);
  std::vector<double> rowC(rows, 0.0), rowF(rows, 0.0);
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j) {
      double cont = 0.0, fluxSum = 0.0;
      const auto row = static_cast<std::size_t>(j) +
                       static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(k);
      for (int i = 0; i < n[0]; ++i) {
        const long q = ps.idx(i, j, k);
        const auto uq = static_cast<std::size_t>(q);
        const auto c = static_cast<std::size_t>(Lc.idx(i, j, k));
        ps.cx[uq] = ps.cy[uq] = ps.cz[uq] = 0.0;
        if (solid[c]) {
          ps.diag[uq] = 0.0;
          ps.b[uq] = 0.0;
          continue;
        }
        double diag = 0.0, div = 0.0;
        for (int d = 0; d < ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const Layout& L = Lf[ud];
          const auto fm = static_cast<std::size_t>(L.idx(i, j, k));
          const auto fp = static_cast<std::size_t>(L.idx(i, j, k) + L.s[ud]);
          const double cm = epsF[ud][fm] * A[ud] * dco[ud][fm] / rho;
          const double cpv = epsF[ud][fp] * A[ud] * dco[ud][fp] / rho;
          diag += cm + cpv;
          div += F[ud][fp] - F[ud][fm];
          fluxSum += 0.5 * (std::abs(F[ud][fp]) + std::abs(F[ud][fm]));
          if (ftype[ud][fp] == Unknown) {
            if (d == 0)
              ps.cx[uq] = cpv;
            else if (d == 1)
              ps.cy[uq] = cpv;
            else
              ps.cz[uq] = cpv;
          }
        }
        if (dt > 0.0) div += V * (eps[c] - epsOld[c]) / dt;
        ps.diag[uq] = diag > 0.0 ? diag : 0.0;
        ps.b[uq] = diag > 0.0 ? -div : 0.0;
        cont += std::abs(div);
      }
      rowC[row] = cont;
      rowF[row] = fluxSum;
    }
  double cont = 0.0;
  contNorm = 0.0;
  for (std::size_t q = 0; q < rows; ++q) {
    cont += rowC[q];
    contNorm += rowF[q];
  }
  return cont;
}

void FlowSolver::Impl::correct(double alphaP) {
  const auto& n = grid.counts;
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const Layout& L = Lf[ud];
    const long sps = ps.s[ud];
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
    for (int k = 0; k < L.n[2]; ++k)
      for (int j = 0; j < L.n[1]; ++j)
        for (int i = 0; i < L.n[0]; ++i) {
          const auto f = static_cast<std::size_t>(L.idx(i, j, k));
          const std::uint8_t t = ftype[ud][f];
          if (t != Unknown && t != OutletP) continue;
          const long qp = ps.idx(i, j, k);  // cell on the + side (may be a ghost: pc = 0)
          const long qm = qp - sps;
          const std::array<int, 3> c{i, j, k};
          const double pp = c[ud] < n[ud] ? pc[static_cast<std::size_t>(qp)] : 0.0;
          const double pm = c[ud] > 0 ? pc[static_cast<std::size_t>(qm)] : 0.0;
          u[ud][f] += dco[ud][f] * (pm - pp) / rho;
        }
  }
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(Lc.size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto c = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (!solid[c]) p[c] += alphaP * pc[static_cast<std::size_t>(ps.idx(i, j, k))];
      }
  if (!hasOutlet) {
    // Pressure level: zero mean over fluid cells.
    double s = 0.0, m = 0.0;
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const auto c = static_cast<std::size_t>(Lc.idx(i, j, k));
          if (!solid[c]) {
            s += p[c];
            m += 1.0;
          }
        }
    const double mean = m > 0 ? s / m : 0.0;
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const auto c = static_cast<std::size_t>(Lc.idx(i, j, k));
          if (!solid[c]) p[c] -= mean;
        }
  }
  fillCellGhosts(p);
}

void FlowSolver::Impl::distributeSource() {
  const auto& n = grid.counts;
  for (int d = 0; d < 3; ++d) {
    std::fill(src[static_cast<std::size_t>(d)].begin(), src[static_cast<std::size_t>(d)].end(),
              0.0);
    std::fill(srcBeta[static_cast<std::size_t>(d)].begin(),
              srcBeta[static_cast<std::size_t>(d)].end(), 0.0);
  }
  applied.setZero();
  dropped.setZero();
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Vec3& N = cellSource[gidx(i, j, k)];
        const double beta = cellBeta[gidx(i, j, k)];
        const auto c = static_cast<std::size_t>(Lc.idx(i, j, k));
        // A cell's value goes to its solvable faces in direction d: half to each, or all to the
        // one solvable face; false when neither is solvable. The source and the drag coefficient
        // follow the same rule, so where the source is dropped, so is the implicit part.
        const auto toFaces = [&](std::size_t ud, double value, std::vector<double>& faces) {
          const Layout& L = Lf[ud];
          const auto fm = static_cast<std::size_t>(L.idx(i, j, k));
          const auto fp = static_cast<std::size_t>(L.idx(i, j, k) + L.s[ud]);
          const bool um = ftype[ud][fm] == Unknown, up = ftype[ud][fp] == Unknown;
          if (um && up) {
            faces[fm] += 0.5 * value;
            faces[fp] += 0.5 * value;
          } else if (um) {
            faces[fm] += value;
          } else if (up) {
            faces[fp] += value;
          }
          return um || up;
        };
        if (beta > 0.0 && !solid[c])
          for (std::size_t ud = 0; ud < static_cast<std::size_t>(ndim); ++ud)
            toFaces(ud, beta, srcBeta[ud]);
        for (int d = 0; d < 3; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          if (N[d] != 0.0 && (d >= ndim || solid[c] || !toFaces(ud, N[d], src[ud])))
            dropped[d] += N[d];
        }
      }
  // The applied total as summed over the faces (what the momentum equations see).
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    applied[d] = deterministicSum(src[ud].size(), [&](std::size_t f) { return src[ud][f]; });
  }
  if (dropped.norm() > 0.0)
    log.warning(
        std::string(fmt() << "momentum source: " << dropped.transpose()
                          << " N could not be applied (solid cells, inactive z in 2D, or cells "
                             "without a solvable face)"));
}

[[noreturn]] void FlowSolver::Impl::numericalFailure(const std::string& field, int i, int j, int k,
                                                     const std::string& what) const {
  throw numericalError(fmt() << "CFD numerical failure: " << what << " in field '" << field
                             << "' at cell (" << i << ", " << j << ", " << k
                             << ") at t = " << simTime << " s");
}

// The first face velocity v with bad(v): throws the numerical error what(v) naming its component
// ("velocity-x", ...) and cell (the face's index clamped to the cells).
template <class Bad, class What>
void FlowSolver::Impl::failOnFace(Bad bad, What what) const {
  static const char* names[3] = {"velocity-x", "velocity-y", "velocity-z"};
  for (int d = 0; d < ndim; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    const Layout& L = Lf[ud];
    for (int k = 0; k < L.n[2]; ++k)
      for (int j = 0; j < L.n[1]; ++j)
        for (int i = 0; i < L.n[0]; ++i) {
          const double v = u[ud][static_cast<std::size_t>(L.idx(i, j, k))];
          if (bad(v)) {
            std::array<int, 3> c{i, j, k};
            c[ud] = std::min(c[ud], grid.counts[ud] - 1);
            numericalFailure(names[d], c[0], c[1], c[2], what(v));
          }
        }
  }
}

void FlowSolver::Impl::checkFinite(const char* what) const {
  failOnFace(
      [](double v) { return !std::isfinite(v); },
      [&](double v) { return std::string(fmt() << "non-finite value (" << v << ") " << what); });
  const auto& n = grid.counts;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        if (!std::isfinite(p[static_cast<std::size_t>(Lc.idx(i, j, k))]))
          numericalFailure("pressure", i, j, k, std::string("non-finite value ") + what);
  if (keps && turbInit) checkTurbulence(what);
}

// A finite runaway (e.g. a backflow through an outlet feeding itself) is caught by a bound on the
// face velocities: speedLimit x the reference speed (largest |inlet bulk velocity| so far, the wall
// speeds); nothing is checked before there is a reference speed.
void FlowSolver::Impl::checkSpeed(const char* what) const {
  double ref = uinMax;
  for (const auto& bc : set.boundary) ref = std::max(ref, bc.wallVelocity.norm());
  if (!(set.speedLimit > 0.0) || !(ref > 0.0)) return;
  const double lim = set.speedLimit * ref;
  failOnFace([lim](double v) { return std::abs(v) > lim; },
             [&](double v) {
               return std::string(fmt() << "face velocity " << v << " m/s beyond cfd.speedLimit "
                                        << set.speedLimit << " x the reference speed " << ref
                                        << " m/s (largest inlet bulk velocity so far, wall speeds) "
                                        << what);
             });
}

FlowSolver::Impl::IterStats FlowSolver::Impl::iterate(double alphaU, double alphaP, double dt) {
  IterStats st;
  updateTurbulence(dt);
  updateResistance();
  fillGhosts();
  double momMax = 0.0;
  // Velocity scale of the residual normalisation: the largest face velocity, inlet or wall speed.
  double uref = std::abs(Uin);
  for (const auto& bc : set.boundary) uref = std::max(uref, bc.wallVelocity.norm());
  for (int d = 0; d < ndim; ++d)
    for (double v : u[static_cast<std::size_t>(d)]) uref = std::max(uref, std::abs(v));
  uref = std::max(uref, 1e-30);
  for (int d = 0; d < ndim; ++d) assemble(d, dt, uref);
  for (int d = 0; d < ndim; ++d) {
    double r = 0, nrm = 0;
    relaxAndResidual(d, alphaU, r, nrm);
    momMax = std::max(momMax, nrm > 1e-300 ? r / (nrm * uref) : (r > 0 ? 1.0 : 0.0));
    for (int s = 0; s < set.momentumSweeps; ++s) {
      sweep(d, 0);
      sweep(d, 1);
      sweep(d, 1);
      sweep(d, 0);
    }
  }
  setOutletVelocities();
  fluxes();
  double contNorm = 0.0;
  const double cont = buildPressure(dt, contNorm);
  std::fill(pc.begin(), pc.end(), 0.0);
  const auto ls = psolver->solve(ps, pc, set.pressureRelTol, set.pressureMaxIter);
  st.pIters = ls.iterations;
  correct(alphaP);
  fluxes();
  st.mom = momMax;
  st.cont = contNorm > 1e-300 ? cont / contNorm : (cont > 0 ? 1.0 : 0.0);
  if (!std::isfinite(st.mom) || !std::isfinite(st.cont)) checkFinite("(residual not finite)");
  return st;
}

double FlowSolver::Impl::maxDivergence() const {
  const auto& n = grid.counts;
  double m = 0.0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto c = static_cast<std::size_t>(Lc.idx(i, j, k));
        if (solid[c]) continue;
        double div = 0.0;
        for (int d = 0; d < ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const Layout& L = Lf[ud];
          const auto fm = static_cast<std::size_t>(L.idx(i, j, k));
          const auto fp = static_cast<std::size_t>(L.idx(i, j, k) + L.s[ud]);
          div += F[ud][fp] - F[ud][fm];
        }
        if (lastDt > 0.0) div += V * (eps[c] - epsOld[c]) / lastDt;
        m = std::max(m, std::abs(div) / V);
      }
  return m;
}

double FlowSolver::Impl::interpFace(int d, const Vec3& x) const {
  const auto ud = static_cast<std::size_t>(d);
  if (d >= ndim) return 0.0;
  const Layout& L = Lf[ud];
  std::array<int, 3> i0{};
  std::array<double, 3> w{};
  for (int e = 0; e < 3; ++e) {
    const auto ue = static_cast<std::size_t>(e);
    double s = (x[e] - grid.origin[e]) / h[ue] - (e == d ? 0.0 : 0.5);
    const int nmax = L.n[ue] - 1;
    if (e >= ndim || nmax == 0) {
      i0[ue] = 0;
      w[ue] = 0.0;
      continue;
    }
    s = std::clamp(s, 0.0, static_cast<double>(nmax));
    i0[ue] = std::min(static_cast<int>(s), nmax - 1);
    w[ue] = s - i0[ue];
  }
  double v = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int a = c & 1, bb = (c >> 1) & 1, cc = (c >> 2) & 1;
    const double wt = (a ? w[0] : 1 - w[0]) * (bb ? w[1] : 1 - w[1]) * (cc ? w[2] : 1 - w[2]);
    if (wt == 0.0) continue;
    v += wt * u[ud][static_cast<std::size_t>(L.idx(i0[0] + a, i0[1] + bb, i0[2] + cc))];
  }
  return v;
}

double FlowSolver::Impl::interpCell(const std::vector<double>& a, const Vec3& x) const {
  std::array<int, 3> i0{};
  std::array<double, 3> w{};
  for (int e = 0; e < 3; ++e) {
    const auto ue = static_cast<std::size_t>(e);
    const int nmax = grid.counts[ue] - 1;
    double s = (x[e] - grid.origin[e]) / h[ue] - 0.5;
    if (nmax == 0) {
      i0[ue] = 0;
      w[ue] = 0.0;
      continue;
    }
    s = std::clamp(s, 0.0, static_cast<double>(nmax));
    i0[ue] = std::min(static_cast<int>(s), nmax - 1);
    w[ue] = s - i0[ue];
  }
  double v = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int ia = c & 1, ib = (c >> 1) & 1, ic = (c >> 2) & 1;
    const double wt = (ia ? w[0] : 1 - w[0]) * (ib ? w[1] : 1 - w[1]) * (ic ? w[2] : 1 - w[2]);
    if (wt == 0.0) continue;
    v += wt * a[static_cast<std::size_t>(Lc.idx(i0[0] + ia, i0[1] + ib, i0[2] + ic))];
  }
  return v;
}

// ------------------------------------------------------------------------------- facade

FlowSolver::FlowSolver(const CfdSettings& s, const GridSpec& g)
    : impl_(std::make_unique<Impl>(s, g)) {}
FlowSolver::~FlowSolver() = default;

double FlowSolver::stableTimeStep() const { return stableTimeStepLimit().dt; }

FlowSolver::StepLimit FlowSolver::stableTimeStepLimit() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  double rate = 0.0, nuMax = m.nu;
  std::array<int, 3> fastest{-1, -1, -1}, viscous{-1, -1, -1};
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        double r = 0.0;
        for (int d = 0; d < m.ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const long f = m.Lf[ud].idx(i, j, k);
          const double a =
              std::max(std::abs(m.u[ud][static_cast<std::size_t>(f)]),
                       std::abs(m.u[ud][static_cast<std::size_t>(f + m.Lf[ud].s[ud])]));
          r += a / m.h[ud];
        }
        if (r > rate) {
          rate = r;
          fastest = {i, j, k};
        }
        const double nuCell = m.nuEff[static_cast<std::size_t>(m.Lc.idx(i, j, k))];
        if (nuCell > nuMax) {
          nuMax = nuCell;
          viscous = {i, j, k};
        }
      }
  double inletRate = 0.0;
  for (int d = 0; d < m.ndim; ++d) inletRate += std::abs(m.Uin) / m.h[static_cast<std::size_t>(d)];
  StepLimit lim{m.set.maxTimeStep, "max", {-1, -1, -1}, 0.0};
  const double r = std::max(rate, inletRate);
  if (r > 0.0 && m.set.courant / r < lim.dt) {
    if (inletRate >= rate)
      lim = {m.set.courant / r, "inlet", {-1, -1, -1}, inletRate};
    else
      lim = {m.set.courant / r, "courant", fastest, rate};
  }
  double invh2 = 0.0;
  for (int d = 0; d < m.ndim; ++d)
    invh2 += 1.0 / (m.h[static_cast<std::size_t>(d)] * m.h[static_cast<std::size_t>(d)]);
  const double dtVisc = m.set.viscousNumber / (nuMax * invh2);
  if (dtVisc < lim.dt) lim = {dtVisc, "viscous", viscous, nuMax};
  return lim;
}

void FlowSolver::setInletVelocity(double U) {
  if (!std::isfinite(U))
    throw numericalError(fmt() << "setInletVelocity: U = " << U << " m/s is not finite");
  impl_->Uin = U;
  impl_->uinMax = std::max(impl_->uinMax, std::abs(U));
  impl_->applyBoundaryValues();
  impl_->fluxes();
}
double FlowSolver::inletVelocity() const { return impl_->Uin; }

void FlowSolver::setPorosity(const std::vector<double>& e, const std::vector<Vec3>& vs) {
  Impl& m = *impl_;
  const auto& n = m.grid.counts;
  if (e.size() != m.grid.cellCount() || (!vs.empty() && vs.size() != m.grid.cellCount()))
    throw numericalError(fmt() << "setPorosity: got " << e.size() << " porosities and " << vs.size()
                               << " solid velocities, expected " << m.grid.cellCount()
                               << " (one per cell)");
  long low = 0, high = 0;
  double lowest = 1.0;
  std::array<int, 3> lowestAt{0, 0, 0};
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const std::size_t g = m.gidx(i, j, k);
        const auto c = static_cast<std::size_t>(m.Lc.idx(i, j, k));
        double v = e[g];
        if (!std::isfinite(v))
          m.numericalFailure("porosity", i, j, k, fmt() << "setPorosity got " << v);
        if (m.solid[c]) continue;
        if (v < m.set.minPorosity) {
          if (v < lowest) {
            lowest = v;
            lowestAt = {i, j, k};
          }
          v = m.set.minPorosity;
          ++low;
        } else if (v > 1.0) {
          v = 1.0;
          ++high;
        }
        m.epsTarget[c] = v;
        m.solidVel[c] = vs.empty() ? Vec3::Zero() : vs[g];
      }
  if (low > 0) {
    m.clamped += low;
    m.log.warning(std::string(fmt() << "setPorosity: " << low << " cell(s) below porosity.min = "
                                    << m.set.minPorosity << " clamped (lowest " << lowest
                                    << " at cell (" << lowestAt[0] << ", " << lowestAt[1] << ", "
                                    << lowestAt[2] << "), t = " << m.simTime << " s)"));
  }
  if (high > 0)
    m.log.warning(std::string(fmt() << "setPorosity: " << high << " cell(s) above 1 clamped to 1"));
}

// Copies a per-cell diameter field (grid order, m, >= 0) into `into` (cell layout); `field` names
// it in the messages.
void FlowSolver::Impl::setCellDiameters(const char* field, const std::vector<double>& d,
                                        std::vector<double>& into) {
  const auto& n = grid.counts;
  if (d.size() != grid.cellCount())
    throw numericalError(fmt() << "set" << static_cast<char>(std::toupper(field[0])) << field + 1
                               << ": got " << d.size() << " values, expected " << grid.cellCount());
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const double v = d[gidx(i, j, k)];
        if (!(v >= 0.0) || !std::isfinite(v))
          numericalFailure(field, i, j, k, fmt() << "value " << v << " m, expected >= 0");
        into[static_cast<std::size_t>(Lc.idx(i, j, k))] = v;
      }
}

void FlowSolver::setGrainDiameter(const std::vector<double>& d) {
  impl_->setCellDiameters("grainDiameter", d, impl_->grainD);
}

void FlowSolver::setParticleDiameter(const std::vector<double>& d) {
  impl_->setCellDiameters("particleDiameter", d, impl_->partD);
}

void FlowSolver::setParticleMomentumSource(const std::vector<Vec3>& s,
                                           const std::vector<double>& beta) {
  Impl& m = *impl_;
  if (s.size() != m.grid.cellCount())
    throw numericalError(fmt() << "setParticleMomentumSource: got " << s.size()
                               << " values, expected " << m.grid.cellCount());
  if (!beta.empty() && beta.size() != m.grid.cellCount())
    throw numericalError(fmt() << "setParticleMomentumSource: got " << beta.size()
                               << " drag coefficients, expected " << m.grid.cellCount());
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!s[i].allFinite())
      throw numericalError(fmt() << "setParticleMomentumSource: non-finite force at cell index "
                                 << i << " at t = " << m.simTime << " s");
  for (std::size_t i = 0; i < beta.size(); ++i)
    if (!(beta[i] >= 0.0) || !std::isfinite(beta[i]))
      throw numericalError(fmt() << "setParticleMomentumSource: drag coefficient " << beta[i]
                                 << " kg/s at cell index " << i << " at t = " << m.simTime
                                 << " s, expected finite and >= 0");
  m.cellSource = s;
  if (beta.empty())
    std::fill(m.cellBeta.begin(), m.cellBeta.end(), 0.0);
  else
    m.cellBeta = beta;
  m.distributeSource();
}

Vec3 FlowSolver::appliedMomentumSource() const { return impl_->applied; }
Vec3 FlowSolver::droppedMomentumSource() const { return impl_->dropped; }

StepReport FlowSolver::advance(double dt) {
  Impl& m = *impl_;
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw numericalError(fmt() << "advance: dt = " << dt << " s, expected > 0");
  m.lastDt = dt;
  m.uOld = m.u;
  if (m.keps) {
    if (!m.turbInit) m.initKEpsilon();
    m.kOld = m.kTurb;
    m.dissOld = m.dissip;
  }
  m.epsOld = m.eps;
  m.epsFOld = m.epsF;
  // Porosity relaxation: eps <- eps + clamp((target - eps)(1 - exp(-dt/tau)), +-maxRate dt).
  const double tau = m.set.porosityRelaxationTime;
  const double a = tau > 0.0 ? -std::expm1(-dt / tau) : 1.0;
  const double lim = m.set.maxPorosityRate * dt;
  for (std::size_t c = 0; c < m.Lc.size; ++c) {
    if (m.solid[c]) continue;
    const double de = std::clamp(a * (m.epsTarget[c] - m.eps[c]), -lim, lim);
    m.eps[c] = m.eps[c] + de;
  }
  m.fillCellGhosts(m.eps);
  m.facePorosity();
  m.applyBoundaryValues();
  m.fluxes();
  StepReport rep;
  rep.dt = dt;
  double first = -1.0;
  for (int it = 1; it <= m.set.transientMaxOuter; ++it) {
    const auto st = m.iterate(m.set.transientVelocityRelaxation,
                              m.set.simplec ? 1.0 : m.set.pressureRelaxation, dt);
    rep.outerIterations = it;
    rep.pressureIterations += st.pIters;
    rep.momentumResidual = st.mom;
    rep.continuityResidual = st.cont;
    const double r = std::max(st.mom, st.cont);
    if (Logger::level() == LogLevel::Debug)
      m.log.debug(std::string(fmt()
                              << "t = " << m.simTime + dt << " outer " << it << ": momentum "
                              << st.mom << " continuity " << st.cont << " p-iters " << st.pIters));
    if (first < 0) first = std::max(r, 1e-300);
    if (r > m.set.divergenceLimit * std::max(first, 1.0)) {
      m.checkFinite("(outer iterations diverging)");
      throw numericalError(fmt() << "CFD outer iterations diverge at t = " << m.simTime + dt
                                 << " s: residual " << r << " (first " << first << ")");
    }
    if (r < m.set.transientTolerance) {
      rep.converged = true;
      break;
    }
  }
  m.checkFinite("after time step");
  m.simTime += dt;
  m.checkSpeed("after time step");
  rep.time = m.simTime;
  m.lastMaxDiv = m.maxDivergence();
  if (m.recordHistory && !m.set.probes.empty()) {
    auto s = sampleProbes();
    m.history.insert(m.history.end(), s.begin(), s.end());
  }
  return rep;
}

SteadyReport FlowSolver::solveSteady(int maxIter, double tol) {
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  m.lastDt = 0.0;
  m.eps = m.epsTarget;
  m.fillCellGhosts(m.eps);
  m.epsOld = m.eps;
  m.facePorosity();
  m.epsFOld = m.epsF;
  m.applyBoundaryValues();
  m.fluxes();
  SteadyReport rep;
  double best = 1e300;
  const double alphaP = m.set.simplec ? m.set.pressureRelaxation : m.set.pressureRelaxation;
  for (int it = 1; it <= maxIter; ++it) {
    const auto st = m.iterate(m.set.velocityRelaxation, alphaP, 0.0);
    rep.iterations = it;
    rep.pressureIterations += st.pIters;
    rep.momentumResidual = st.mom;
    rep.continuityResidual = st.cont;
    const double r = std::max(st.mom, st.cont);
    if (Logger::level() == LogLevel::Debug && (it % 50 == 0 || it < 10))
      m.log.debug(std::string(fmt() << "SIMPLE " << it << ": momentum " << st.mom << " continuity "
                                    << st.cont << " p-iters " << st.pIters));
    if (!std::isfinite(r)) m.checkFinite("(SIMPLE residual not finite)");
    best = std::min(best, r);
    if (it > 10 && r > m.set.divergenceLimit * std::max(best, 1e-12) && r > 1.0) {
      m.checkFinite("(SIMPLE diverging)");
      throw numericalError(fmt() << "SIMPLE diverges at iteration " << it << " (t = " << m.simTime
                                 << " s): residual " << r << ", best " << best);
    }
    if (r < tol) {
      rep.converged = true;
      break;
    }
  }
  m.checkFinite("after steady solve");
  m.checkSpeed("after steady solve");
  m.lastMaxDiv = m.maxDivergence();
  rep.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (m.recordHistory && !m.set.probes.empty()) {
    auto s = sampleProbes();
    m.history.insert(m.history.end(), s.begin(), s.end());
  }
  return rep;
}

double FlowSolver::time() const { return impl_->simTime; }
void FlowSolver::setTime(double t) { impl_->simTime = t; }

std::vector<Vec3> FlowSolver::velocity() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  std::vector<Vec3> out(m.grid.cellCount(), Vec3::Zero());
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        if (m.solid[static_cast<std::size_t>(m.Lc.idx(i, j, k))]) continue;
        Vec3 v(0, 0, 0);
        for (int d = 0; d < m.ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const long f = m.Lf[ud].idx(i, j, k);
          v[d] = 0.5 * (m.u[ud][static_cast<std::size_t>(f)] +
                        m.u[ud][static_cast<std::size_t>(f + m.Lf[ud].s[ud])]);
        }
        out[m.gidx(i, j, k)] = v;
      }
  return out;
}

std::vector<double> FlowSolver::pressure() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  std::vector<double> out(m.grid.cellCount(), 0.0);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto c = static_cast<std::size_t>(m.Lc.idx(i, j, k));
        out[m.gidx(i, j, k)] = m.solid[c] ? 0.0 : m.p[c];
      }
  return out;
}

std::vector<double> FlowSolver::porosity() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  std::vector<double> out(m.grid.cellCount(), 0.0);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto c = static_cast<std::size_t>(m.Lc.idx(i, j, k));
        out[m.gidx(i, j, k)] = m.solid[c] ? 0.0 : m.eps[c];
      }
  return out;
}

std::vector<Vec3> FlowSolver::pressureGradient() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  std::vector<Vec3> out(m.grid.cellCount(), Vec3::Zero());
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const auto c = static_cast<std::size_t>(m.Lc.idx(i, j, k));
        if (m.solid[c]) continue;
        Vec3 g(0, 0, 0);
        for (int d = 0; d < m.ndim; ++d) {
          const auto ud = static_cast<std::size_t>(d);
          const Layout& L = m.Lf[ud];
          const auto fm = static_cast<std::size_t>(L.idx(i, j, k));
          const auto fp = static_cast<std::size_t>(L.idx(i, j, k) + L.s[ud]);
          const long sc = m.Lc.s[ud];
          double sum = 0.0;
          int cnt = 0;
          auto faceGrad = [&](std::size_t f, bool plus) {
            const std::uint8_t t = m.ftype[ud][f];
            if (t == Unknown) {
              const auto o = static_cast<std::size_t>(static_cast<long>(c) + (plus ? sc : -sc));
              sum += plus ? (m.p[o] - m.p[c]) / m.h[ud] : (m.p[c] - m.p[o]) / m.h[ud];
              ++cnt;
            } else if (t == OutletP) {
              const double pb = m.set.boundary[2 * ud + (plus ? 1 : 0)].pressure;
              sum += plus ? (pb - m.p[c]) / (0.5 * m.h[ud]) : (m.p[c] - pb) / (0.5 * m.h[ud]);
              ++cnt;
            }
          };
          faceGrad(fm, false);
          faceGrad(fp, true);
          g[d] = cnt > 0 ? sum / cnt : 0.0;
        }
        out[m.gidx(i, j, k)] = g;
      }
  return out;
}

std::vector<double> FlowSolver::turbulentKineticEnergy() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  std::vector<double> out(m.grid.cellCount(), 0.0);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        out[m.gidx(i, j, k)] = m.kTurb[static_cast<std::size_t>(m.Lc.idx(i, j, k))];
  return out;
}

std::vector<double> FlowSolver::turbulentDissipation() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  std::vector<double> out(m.grid.cellCount(), 0.0);
  if (!m.keps) return out;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        out[m.gidx(i, j, k)] = m.dissip[static_cast<std::size_t>(m.Lc.idx(i, j, k))];
  return out;
}

std::vector<double> FlowSolver::eddyViscosity() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  std::vector<double> out(m.grid.cellCount(), 0.0);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        out[m.gidx(i, j, k)] = m.nut[static_cast<std::size_t>(m.Lc.idx(i, j, k))];
  return out;
}

std::vector<double> FlowSolver::velocityFluctuation() const {
  auto k = turbulentKineticEnergy();
  for (auto& v : k) v = std::sqrt(2.0 * std::max(v, 0.0) / 3.0);
  return k;
}

std::vector<std::uint8_t> FlowSolver::solidMask() const {
  const Impl& m = *impl_;
  const auto& n = m.grid.counts;
  std::vector<std::uint8_t> out(m.grid.cellCount(), 0);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        out[m.gidx(i, j, k)] = m.solid[static_cast<std::size_t>(m.Lc.idx(i, j, k))];
  return out;
}

Vec3 FlowSolver::velocityAt(const Vec3& x) const {
  return Vec3(impl_->interpFace(0, x), impl_->interpFace(1, x), impl_->interpFace(2, x));
}
double FlowSolver::pressureAt(const Vec3& x) const { return impl_->interpCell(impl_->p, x); }
double FlowSolver::turbulentKineticEnergyAt(const Vec3& x) const {
  return impl_->interpCell(impl_->kTurb, x);
}
bool FlowSolver::hasTurbulentDissipation() const { return impl_->keps; }

bool FlowSolver::hasTurbulentKineticEnergy() const {
  return impl_->set.turbulenceModel != "laminar";
}

double FlowSolver::faceVelocity(int d, int i, int j, int k) const {
  const auto ud = static_cast<std::size_t>(d);
  return impl_->u[ud][static_cast<std::size_t>(impl_->Lf[ud].idx(i, j, k))];
}

std::vector<ProbeSample> FlowSolver::sampleProbes() const {
  std::vector<ProbeSample> out;
  for (const auto& pr : impl_->set.probes)
    out.push_back({pr.name, pr.position, impl_->simTime, velocityAt(pr.position),
                   pressureAt(pr.position), turbulentKineticEnergyAt(pr.position)});
  return out;
}
const std::vector<ProbeSample>& FlowSolver::probeHistory() const { return impl_->history; }
void FlowSolver::setProbeHistoryEnabled(bool on) {
  impl_->recordHistory = on;
  if (!on) std::vector<ProbeSample>().swap(impl_->history);
}

double FlowSolver::maxDivergence() const { return impl_->maxDivergence(); }
long FlowSolver::clampedPorosityCount() const { return impl_->clamped; }
const Logger& FlowSolver::logger() const { return impl_->log; }
const CfdSettings& FlowSolver::settings() const { return impl_->set; }
const GridSpec& FlowSolver::grid() const { return impl_->grid; }

// ------------------------------------------------------------------------------- checkpoint
namespace {
using binary::put;
template <class T>
void get(std::istream& in, T& v) {  // a short read leaves `in` failed: checked by the caller
  (void)binary::read(in, v);
}
void putVec(std::ostream& o, const std::vector<double>& v) { binary::putDoubles(o, v); }
void getVec(std::istream& in, std::vector<double>& v, const char* what) {
  const std::size_t expected = v.size();
  if (!binary::readDoubles(in, v, expected) || v.size() != expected)
    throw ioError(fmt() << "CFD checkpoint: field '" << what << "' is truncated or does not have "
                        << expected << " values (this grid's)");
}
}  // namespace

void FlowSolver::save(std::ostream& o) const {
  const Impl& m = *impl_;
  o.write(kMagic, sizeof(kMagic));
  put(o, kSaveVersion);
  for (int d = 0; d < 3; ++d)
    put(o, static_cast<std::int32_t>(m.grid.counts[static_cast<std::size_t>(d)]));
  for (int d = 0; d < 3; ++d) put(o, m.grid.spacing[d]);
  put(o, m.simTime);
  put(o, m.lastDt);
  put(o, m.Uin);
  put(o, static_cast<std::int64_t>(m.clamped));
  for (int d = 0; d < 3; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    putVec(o, m.u[ud]);
    putVec(o, m.uOld[ud]);
    putVec(o, m.src[ud]);
  }
  putVec(o, m.p);
  putVec(o, m.eps);
  putVec(o, m.epsOld);
  putVec(o, m.epsTarget);
  putVec(o, m.grainD);
  std::vector<double> sv(3 * m.solidVel.size()), cs(3 * m.cellSource.size());
  for (std::size_t i = 0; i < m.solidVel.size(); ++i)
    for (int d = 0; d < 3; ++d) sv[3 * i + static_cast<std::size_t>(d)] = m.solidVel[i][d];
  for (std::size_t i = 0; i < m.cellSource.size(); ++i)
    for (int d = 0; d < 3; ++d) cs[3 * i + static_cast<std::size_t>(d)] = m.cellSource[i][d];
  putVec(o, sv);
  putVec(o, cs);
  putVec(o, m.partD);  // version 3
  // Version 2: the transported turbulence (k, eps) and whether it was initialised.
  put(o, static_cast<std::uint8_t>(m.turbInit ? 1 : 0));
  putVec(o, m.kTurb);
  putVec(o, m.keps ? m.dissip : std::vector<double>(m.kTurb.size(), 0.0));
  putVec(o, m.cellBeta);  // version 4
  if (!o) throw ioError("CFD checkpoint: write failed");
}

void FlowSolver::restore(std::istream& in) {
  Impl& m = *impl_;
  char magic[8] = {};
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw ioError("CFD checkpoint: not an ArmorFlow CFD state (bad magic)");
  std::uint32_t ver = 0;
  get(in, ver);
  if (ver < 1 || ver > kSaveVersion)
    throw ioError(fmt() << "CFD checkpoint: version " << ver << ", this build reads versions 1 to "
                        << kSaveVersion);
  for (int d = 0; d < 3; ++d) {
    std::int32_t c = 0;
    get(in, c);
    if (c != m.grid.counts[static_cast<std::size_t>(d)])
      throw ioError(fmt() << "CFD checkpoint: grid counts[" << d << "] = " << c << ", solver has "
                          << m.grid.counts[static_cast<std::size_t>(d)]);
  }
  for (int d = 0; d < 3; ++d) {
    double s = 0;
    get(in, s);
    if (std::abs(s - m.grid.spacing[d]) > 1e-12 * m.grid.spacing[d])
      throw ioError(fmt() << "CFD checkpoint: spacing[" << d << "] = " << s << " m, solver has "
                          << m.grid.spacing[d] << " m");
  }
  get(in, m.simTime);
  get(in, m.lastDt);
  get(in, m.Uin);
  std::int64_t cl = 0;
  get(in, cl);
  m.clamped = cl;
  for (int d = 0; d < 3; ++d) {
    const auto ud = static_cast<std::size_t>(d);
    getVec(in, m.u[ud], "velocity");
    getVec(in, m.uOld[ud], "velocity (old)");
    getVec(in, m.src[ud], "momentum source");
  }
  getVec(in, m.p, "pressure");
  getVec(in, m.eps, "porosity");
  getVec(in, m.epsOld, "porosity (old)");
  getVec(in, m.epsTarget, "porosity (target)");
  getVec(in, m.grainD, "grain diameter");
  std::vector<double> sv(3 * m.solidVel.size()), cs(3 * m.cellSource.size());
  getVec(in, sv, "solid velocity");
  getVec(in, cs, "cell momentum source");
  if (ver >= 3)
    getVec(in, m.partD, "particle diameter");
  else
    std::fill(m.partD.begin(), m.partD.end(), 0.0);
  if (ver >= 2) {
    std::uint8_t ti = 0;
    get(in, ti);
    std::vector<double> kk(m.kTurb.size()), ee(m.kTurb.size());
    getVec(in, kk, "turbulent kinetic energy");
    getVec(in, ee, "dissipation rate");
    if (!in) throw ioError("CFD checkpoint: truncated");
    m.kTurb = kk;
    if (m.keps) {
      m.dissip = ee;
      m.turbInit = ti != 0;
    }
  } else if (m.keps) {
    m.turbInit = false;  // a version-1 state has no k and eps: restart them from the inlet values
  }
  if (ver >= 4)
    getVec(in, m.cellBeta, "drag coefficient");
  else
    std::fill(m.cellBeta.begin(), m.cellBeta.end(), 0.0);  // explicit until the next exchange
  if (!in) throw ioError("CFD checkpoint: truncated");
  for (std::size_t i = 0; i < m.solidVel.size(); ++i)
    for (int d = 0; d < 3; ++d) m.solidVel[i][d] = sv[3 * i + static_cast<std::size_t>(d)];
  for (std::size_t i = 0; i < m.cellSource.size(); ++i)
    for (int d = 0; d < 3; ++d) m.cellSource[i][d] = cs[3 * i + static_cast<std::size_t>(d)];
  m.distributeSource();
  m.facePorosity();
  m.fluxes();
  if (m.keps && m.turbInit) {
    m.checkTurbulence("in the restored checkpoint");
    m.eddyViscosityFromKEpsilon();
  }
}

}  // namespace armorflow::cfd
