// Standard k-epsilon (Launder & Spalding 1974) with rough-wall functions in a rough-bed open
// channel (rough wall bottom with ks, free-slip rigid-lid top, inlet/outlet 60 depths apart):
//  (1) the developed profile follows the rough-bed log law u = (u*/kappa) ln(y/z0), kappa = 0.41,
//      z0 = ks/30 (the configured roughness), u* from the momentum balance u*^2 = -(h/rho) dp/dx,
//      within 5 % at every cell of the log region 0.05 < y/h < 0.2 (reference README: rough-bed
//      log law; Nezu & Nakagawa 1993: the log law holds below y/h ~ 0.2 in open channels);
//  (2) the slope: the least-squares kappa of u over ln y equals that of an independent
//      high-resolution solution of the same model equations (1D, fully developed, 400 nodes on a
//      geometric grid, below) within 1 % (log region) and 2 % (0.1 < y/h < 0.7). The standard
//      constants do not give kappa = 0.41 for this fit in an open channel: the continuous model
//      itself gives 0.381 (docs/cfd.md, "k-epsilon: measured");
//  (3) the near-wall k matches the local-equilibrium value u*^2/sqrt(C_mu) within 10 %;
//  (4) k, eps stay positive and a checkpoint restores them bit for bit (transient run);
// plus the kernels (inlet values, wall functions, porous limit) against their formulas (1e-12).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <utility>
#include <vector>

#include "armorflow/cfd/CfdConfig.hpp"
#include "armorflow/cfd/FlowSolver.hpp"
#include "armorflow/cfd/TurbulenceModel.hpp"
#include "armorflow/common/Error.hpp"

using namespace armorflow;
using namespace armorflow::cfd;

namespace {

constexpr double kH = 1.0, kL = 60.0, kU = 1.0, kKs = 0.05;
constexpr int kNx = 120, kNy = 20;

CfdSettings roughChannel() {
  CfdSettings s;
  s.turbulenceModel = "k-epsilon";
  s.boundary[XMin].type = BoundaryType::Inlet;
  s.boundary[XMax].type = BoundaryType::Outlet;
  s.boundary[YMin].type = BoundaryType::Wall;
  s.boundary[YMin].roughness = kKs;
  s.boundary[YMax].type = BoundaryType::FreeSlip;  // rigid-lid water surface
  s.inlet.profile = InletProfile::LogLaw;
  s.inlet.profileAxis = 1;
  s.inlet.roughness = kKs;
  s.convectionScheme = "linear-upwind";
  return s;
}

GridSpec channelGrid() {
  GridSpec g;
  g.counts = {kNx, kNy, 1};
  g.spacing = Vec3(kL / kNx, kH / kNy, kH / kNy);
  return g;
}

// Fully developed open-channel k-epsilon, written independently of FlowSolver: vertex finite
// differences on nodes geometric in y from y0 = 0.002 h to the lid h, driven by the pressure
// gradient G = u*^2/h (shear stress u*^2 (1 - y/h)); node 0 holds the rough log-layer values
// (u = u*/kappa ln(y0/z0), k = u*^2 (1 - y0/h)/sqrt(C_mu), eps = u*^3 (1 - y0/h)/(kappa y0)), the
// lid has zero gradient of u, k and eps (free slip, zero flux). Pseudo-time marching to steady
// state; returns u at the requested heights (linear in ln y between nodes).
std::vector<double> referenceProfile(double ustar, const std::vector<double>& at) {
  constexpr int N = 400;
  constexpr double cmu = 0.09, c1 = 1.44, c2 = 1.92, sk = 1.0, se = 1.3, kap = 0.41;
  constexpr double nu = 1e-6, z0 = kKs / 30.0, y0 = 0.002 * kH, dt = 0.2;
  std::vector<double> y(N), U(N), k(N), e(N), nut(N), P(N);
  for (int i = 0; i < N; ++i) {
    y[i] = y0 * std::pow(kH / y0, double(i) / (N - 1));
    U[i] = ustar / kap * std::log(y[i] / z0);
    k[i] = ustar * ustar / std::sqrt(cmu) * std::max(1.0 - y[i] / kH, 0.05);
    e[i] = ustar * ustar * ustar * std::max(1.0 - y[i] / kH, 0.05) / (kap * y[i]);
  }
  const double G = ustar * ustar / kH;
  // Implicit step of d/dy(g dphi/dy) - sp phi + su = dphi/dt (Thomas algorithm).
  std::vector<double> a(N), b(N), c(N), d(N), cp(N), dp(N);
  auto step = [&](std::vector<double>& phi, const std::vector<double>& g,
                  const std::vector<double>& sp, const std::vector<double>& su, double phi0) {
    b[0] = 1, c[0] = 0, d[0] = phi0;
    for (int i = 1; i < N; ++i) {
      const double dm = y[i] - y[i - 1], gm = 0.5 * (g[i] + g[i - 1]);
      if (i < N - 1) {
        const double dq = y[i + 1] - y[i], w = 0.5 * (dq + dm), gq = 0.5 * (g[i] + g[i + 1]);
        a[i] = gm / (dm * w);
        c[i] = gq / (dq * w);
      } else {
        a[i] = gm / (dm * 0.5 * dm);
        c[i] = 0;
      }
      b[i] = a[i] + c[i] + sp[i] + 1.0 / dt;
      d[i] = su[i] + phi[i] / dt;
    }
    cp[0] = 0, dp[0] = d[0];
    for (int i = 1; i < N; ++i) {
      const double m = b[i] - a[i] * cp[i - 1];
      cp[i] = c[i] / m;
      dp[i] = (d[i] + a[i] * dp[i - 1]) / m;
    }
    phi[N - 1] = dp[N - 1];
    for (int i = N - 2; i >= 0; --i) phi[i] = dp[i] + cp[i] * phi[i + 1];
  };
  std::vector<double> g(N), sp(N), su(N);
  const double eta0 = 1.0 - y0 / kH;
  for (int it = 0; it < 200000; ++it) {
    for (int i = 0; i < N; ++i) nut[i] = cmu * k[i] * k[i] / e[i];
    const std::vector<double> Uold = U;
    for (int i = 0; i < N; ++i) g[i] = nu + nut[i], sp[i] = 0, su[i] = G;
    step(U, g, sp, su, ustar / kap * std::log(y0 / z0));
    for (int i = 0; i < N; ++i) {
      const int l = std::max(i - 1, 0), r = std::min(i + 1, N - 1);
      const double dU = (U[r] - U[l]) / (y[r] - y[l]);
      P[i] = nut[i] * dU * dU;
    }
    for (int i = 0; i < N; ++i) g[i] = nu + nut[i] / sk, sp[i] = e[i] / k[i], su[i] = P[i];
    step(k, g, sp, su, ustar * ustar * eta0 / std::sqrt(cmu));
    for (int i = 0; i < N; ++i) {
      k[i] = std::max(k[i], 1e-12);
      g[i] = nu + nut[i] / se, sp[i] = c2 * e[i] / k[i], su[i] = c1 * P[i] * e[i] / k[i];
    }
    step(e, g, sp, su, ustar * ustar * ustar * eta0 / (kap * y0));
    double change = 0;
    for (int i = 0; i < N; ++i) {
      e[i] = std::max(e[i], 1e-14);
      change = std::max(change, std::abs(U[i] - Uold[i]) / U[i]);
    }
    if (change < 1e-12 * dt) break;
  }
  std::vector<double> out;
  for (double q : at) {
    int i = 1;
    while (i < N - 1 && y[i] < q) ++i;
    const double w = std::log(q / y[i - 1]) / std::log(y[i] / y[i - 1]);
    out.push_back((1 - w) * U[i - 1] + w * U[i]);
  }
  return out;
}

// Least-squares kappa = u* / (slope of u over ln y) of the points with lo <= y/h <= hi.
double fitKappa(double ustar, const std::vector<double>& y, const std::vector<double>& u, double lo,
                double hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t j = 0; j < y.size(); ++j) {
    if (y[j] < lo * kH || y[j] > hi * kH) continue;
    const double X = std::log(y[j]);
    sx += X, sy += u[j], sxx += X * X, sxy += X * u[j];
    ++n;
  }
  return ustar / ((n * sxy - sx * sy) / (n * sxx - sx * sx));
}

struct ChannelResult {
  double ustar = 0, kappa = 0, kappaOuter = 0, kWall = 0, kNext = 0;
  double refKappa = 0, refKappaOuter = 0, maxLogLawError = 0, maxLogLawErrorDepth = 0;
  int iterations = 0;
  bool converged = false;
};

// One steady solve shared by the channel tests (about 7 s in Release).
const ChannelResult& channelResult() {
  static const ChannelResult r = [] {
    ChannelResult c;
    const GridSpec g = channelGrid();
    FlowSolver f(roughChannel(), g);
    f.setInletVelocity(kU);
    const auto t0 = std::chrono::steady_clock::now();
    const auto rep = f.solveSteady(8000, 1e-7);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    c.iterations = rep.iterations;
    c.converged = rep.converged;
    const double x0 = 0.7 * kL, x1 = 0.95 * kL;
    const double dpdx =
        (f.pressureAt(Vec3(x1, 0.5, 0)) - f.pressureAt(Vec3(x0, 0.5, 0))) / (x1 - x0);
    c.ustar = std::sqrt(-kH / 1000.0 * dpdx);
    const double xs = 0.85 * kL;
    std::vector<double> y(kNy), u(kNy);
    for (int j = 0; j < kNy; ++j) {
      y[j] = (j + 0.5) * kH / kNy;
      u[j] = f.velocityAt(Vec3(xs, y[j], 0)).x();
    }
    c.kappa = fitKappa(c.ustar, y, u, 0.05, 0.2);
    c.kappaOuter = fitKappa(c.ustar, y, u, 0.1, 0.7);
    const std::vector<double> ref = referenceProfile(c.ustar, y);
    c.refKappa = fitKappa(c.ustar, y, ref, 0.05, 0.2);
    c.refKappaOuter = fitKappa(c.ustar, y, ref, 0.1, 0.7);
    const auto k = f.turbulentKineticEnergy();
    const int i = static_cast<int>(xs / g.spacing.x());
    c.kWall = k[g.index(i, 0, 0)];
    c.kNext = k[g.index(i, 1, 0)];
    std::printf(
        "k-epsilon channel: %d iterations (%s, %.1f s), u* = %.4f m/s, fitted kappa = %.4f (y/h "
        "0.05-0.2; reference solution of the model %.4f), %.4f (0.1-0.7; reference %.4f), "
        "k_wall = %.5f, k_1 = %.5f, u*^2/sqrt(Cmu) = %.5f\n",
        rep.iterations, rep.converged ? "converged" : "NOT converged", sec, c.ustar, c.kappa,
        c.refKappa, c.kappaOuter, c.refKappaOuter, c.kWall, c.kNext,
        c.ustar * c.ustar / std::sqrt(0.09));
    for (int j = 0; j < kNy; ++j) {
      const double ulog = c.ustar / 0.41 * std::log(y[j] / (kKs / 30));
      const double err = std::abs(u[j] - ulog) / ulog;
      c.maxLogLawErrorDepth = std::max(c.maxLogLawErrorDepth, err);
      if (y[j] >= 0.05 * kH && y[j] <= 0.2 * kH) c.maxLogLawError = std::max(c.maxLogLawError, err);
      std::printf("  y/h %.3f u %.4f  log-law %.4f (%+.2f %%)  model reference %.4f  k %.5f\n",
                  y[j], u[j], ulog, 100 * (u[j] - ulog) / ulog, ref[j], k[g.index(i, j, 0)]);
    }
    std::printf(
        "  largest deviation from the log law: %.2f %% (0.05 < y/h < 0.2), %.2f %% (depth)\n",
        100 * c.maxLogLawError, 100 * c.maxLogLawErrorDepth);
    return c;
  }();
  return r;
}

}  // namespace

TEST(KEpsilon, KernelsMatchTheirFormulas) {
  const auto in = inletTurbulence(2.0, 0.05, 0.07, 0.09);
  EXPECT_NEAR(in.k, 1.5 * 0.1 * 0.1, 1e-15);
  EXPECT_NEAR(in.eps, std::pow(0.09, 0.75) * std::pow(in.k, 1.5) / 0.07, 1e-15);
  EXPECT_NEAR(kEpsilonEddyViscosity(in.k, in.eps, 0.09), 0.09 * in.k * in.k / in.eps, 1e-15);
  // Local equilibrium: with k = u*^2/sqrt(C_mu), production = dissipation = u*^3/(kappa y).
  const double us = 0.07, y = 0.025, k = us * us / std::sqrt(0.09);
  EXPECT_NEAR(wallDissipation(k, y, 0.09, 0.41), us * us * us / (0.41 * y), 1e-12);
  EXPECT_NEAR(wallProduction(us * us, k, y, 0.09, 0.41), us * us * us / (0.41 * y), 1e-12);
  const auto lim = porousTurbulenceLimit(0.45, 0.2, 0.109);
  EXPECT_NEAR(lim.k, 3.7 * 0.55 * std::pow(0.45, 1.5) * 0.04, 1e-15);
  EXPECT_NEAR(lim.eps, 39 * 0.45 * 0.45 * std::pow(0.55, 2.5) * 0.008 / 0.109, 1e-14);
  EXPECT_EQ(porousTurbulenceLimit(1.0, 0.2, 0.109).k, 0.0);
  EXPECT_EQ(makeTurbulenceModel("k-epsilon")->name(), std::string("k-epsilon"));
}

// (1) The profile against the rough-bed log law with kappa = 0.41 and z0 = ks/30, u* from the
// momentum balance: within 5 % at every cell of the log region (measured: 1.3 %). Over the whole
// depth the deviation is reported (3.5 %: the standard model's wake above y/h ~ 0.2).
TEST(KEpsilon, RoughWallChannelFollowsLogLawWithin5Percent) {
  const auto& r = channelResult();
  ASSERT_TRUE(r.converged) << r.iterations;
  EXPECT_LT(r.maxLogLawError, 0.05);
}

// (2) The slope: the discretisation reproduces its model. The continuous standard k-epsilon
// gives a fitted kappa of 0.381 in 0.05 < y/h < 0.2 (the falling shear stress of the open
// channel lowers its length scale below kappa y; at y/h < 0.02 the local kappa is 0.42), so a
// fitted 0.41 within 5 % is not a property of this model; the solver's fit (measured 0.379) must
// equal the reference solution's within 1 %, and within 2 % in 0.1 < y/h < 0.7 (0.355 vs 0.361).
TEST(KEpsilon, RoughWallChannelKappaEqualsContinuousModel) {
  const auto& r = channelResult();
  ASSERT_TRUE(r.converged) << r.iterations;
  EXPECT_NEAR(r.refKappa, 0.381, 0.005);  // the 1D reference itself (see docs/cfd.md)
  EXPECT_NEAR(r.kappa, r.refKappa, 0.01 * r.refKappa);
  EXPECT_NEAR(r.kappaOuter, r.refKappaOuter, 0.02 * r.refKappaOuter);
}

TEST(KEpsilon, NearWallKIsUstarSquaredOverSqrtCmuWithin10Percent) {
  const auto& r = channelResult();
  ASSERT_TRUE(r.converged);
  const double ref = r.ustar * r.ustar / std::sqrt(0.09);
  EXPECT_NEAR(r.kWall, ref, 0.10 * ref);
}

namespace {

// A small transient channel with a porous block (Nakayama & Kuwahara sources active), a moving
// porosity and a blocked box: k and eps must stay positive and a checkpoint must continue bit
// for bit.
CfdSettings porousChannel() {
  CfdSettings s = roughChannel();
  s.boundary[YMin].roughness = 0.01;
  s.porousZones = {{Vec3(0.6, 0.0, -1), Vec3(0.9, 0.1, 1), 0.45, 0.02}};
  s.boxes = {{Vec3(1.2, 0.0, -1), Vec3(1.3, 0.06, 1)}};
  return s;
}
GridSpec smallGrid() {
  GridSpec g;
  g.counts = {40, 12, 1};
  g.spacing = Vec3(0.05, 0.02, 0.02);
  return g;
}
void drive(FlowSolver& f, int steps) {
  const auto& g = f.grid();
  for (int n = 0; n < steps; ++n) {
    std::vector<double> eps = f.porosity();
    for (int j = 0; j < 3; ++j)
      for (int i = 18 + n % 3; i < 22; ++i) eps[g.index(i, j, 0)] = 0.6;
    for (auto& e : eps)
      if (e == 0.0) e = 1.0;  // blocked cells stay solid whatever is passed
    f.setPorosity(eps, {});
    f.advance(0.01);
  }
}

}  // namespace

// Positivity (k, eps > 0 in every fluid cell, the porous block raises k) and a bit-for-bit
// checkpoint of k and eps (exact equality after 4 continued steps, same thread count).
TEST(KEpsilon, PositiveAndCheckpointBitForBit) {
  const GridSpec g = smallGrid();
  FlowSolver a(porousChannel(), g);
  a.setInletVelocity(0.5);
  drive(a, 4);
  std::stringstream ck;
  a.save(ck);
  drive(a, 4);
  FlowSolver b(porousChannel(), g);
  b.restore(ck);
  drive(b, 4);
  const auto ka = a.turbulentKineticEnergy(), kb = b.turbulentKineticEnergy();
  const auto ea = a.turbulentDissipation(), eb = b.turbulentDissipation();
  const auto mask = a.solidMask();
  for (std::size_t c = 0; c < ka.size(); ++c) {
    ASSERT_EQ(ka[c], kb[c]) << c;
    ASSERT_EQ(ea[c], eb[c]) << c;
    if (mask[c]) continue;
    ASSERT_GT(ka[c], 0.0) << c;
    ASSERT_GT(ea[c], 0.0) << c;
  }
  const auto ua = a.velocity(), ub = b.velocity();
  for (std::size_t c = 0; c < ua.size(); ++c) ASSERT_EQ(ua[c], ub[c]) << c;
  const auto up = a.velocityFluctuation();
  EXPECT_NEAR(up[g.index(30, 6, 0)], std::sqrt(2.0 * ka[g.index(30, 6, 0)] / 3.0), 1e-15);
}

// A negative k (here: a corrupted checkpoint) raises Error(Numerical) naming field, cell, time.
TEST(KEpsilon, NegativeKRaisesNumericalErrorNamingFieldCellAndTime) {
  const GridSpec g = smallGrid();
  FlowSolver a(porousChannel(), g);
  a.setInletVelocity(0.5);
  drive(a, 1);
  std::stringstream ck;
  a.save(ck);
  std::string bytes = ck.str();
  // The state ends with the k, eps and drag-coefficient vectors, each [u64 n][n doubles]: find
  // the block that ends at a given offset from its size field.
  auto blockEndingAt = [&](std::size_t end) -> std::pair<std::size_t, std::uint64_t> {
    for (std::uint64_t m = 1; m < end / 8; ++m) {
      std::uint64_t v = 0;
      std::memcpy(&v, bytes.data() + end - 8 * m - 8, 8);
      if (v == m) return {end - 8 * m - 8, m};  // offset of the size field, length
    }
    return {0, 0};
  };
  const auto beta = blockEndingAt(bytes.size());
  ASSERT_GT(beta.second, 0u);
  const auto eps = blockEndingAt(beta.first);
  ASSERT_GT(eps.second, 0u);
  const auto kb = blockEndingAt(eps.first);
  ASSERT_EQ(kb.second, eps.second);
  const std::uint64_t n = kb.second;
  const double neg = -1.0;
  const std::size_t kStart = kb.first + 8;
  for (std::uint64_t q = 0; q < n; ++q) std::memcpy(&bytes[kStart + 8 * q], &neg, 8);
  std::stringstream bad(bytes);
  FlowSolver b(porousChannel(), g);
  try {
    b.restore(bad);
    FAIL() << "expected a numerical error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    const std::string m = e.what();
    EXPECT_NE(m.find("turbulent-kinetic-energy"), std::string::npos) << m;
    EXPECT_NE(m.find("cell (0, 0, 0)"), std::string::npos) << m;
    EXPECT_NE(m.find("t = 0.01"), std::string::npos) << m;
  }
}

TEST(KEpsilon, ConfigKeysAndRegistry) {
  config::Schema schema;
  declareCfdConfig(schema);
  const std::string ref = schema.reference("cfd");
  for (const char* key :
       {"turbulence.c1", "turbulence.c2", "turbulence.sigmaK", "turbulence.sigmaEpsilon",
        "turbulence.inletIntensity", "turbulence.inletLengthScale", "turbulence.relaxation"})
    EXPECT_NE(ref.find(key), std::string::npos) << key;
  EXPECT_NE(ref.find("k-epsilon"), std::string::npos);
}

// The DEM's particle diameters switch on the porous k-epsilon terms (Nakayama & Kuwahara) in
// cells with porosity < 1 and no porous zone, without an Ergun resistance; they are part of the
// checkpoint (a restored solver that is not told them again continues bit for bit), and a
// negative diameter is refused naming the field and the cell.
TEST(KEpsilon, ParticleDiameterDrivesPorousTermsAndIsCheckpointed) {
  const GridSpec g = smallGrid();
  CfdSettings s = roughChannel();
  s.boundary[YMin].roughness = 0.01;
  auto run = [&](FlowSolver& f, int steps) {
    for (int n = 0; n < steps; ++n) {
      std::vector<double> eps(g.cellCount(), 1.0);
      for (int j = 0; j < 3; ++j)
        for (int i = 12; i < 18; ++i) eps[g.index(i, j, 0)] = 0.45;
      f.setPorosity(eps, {});
      f.advance(0.01);
    }
  };
  FlowSolver plain(s, g), withD(s, g);
  plain.setInletVelocity(0.5);
  withD.setInletVelocity(0.5);
  withD.setParticleDiameter(std::vector<double>(g.cellCount(), 0.02));
  run(plain, 6);
  run(withD, 6);
  const std::size_t c = g.index(16, 1, 0);
  std::printf("k in the block: %.6g (diameters) vs %.6g m^2/s^2; u %.6g vs %.6g m/s\n",
              withD.turbulentKineticEnergy()[c], plain.turbulentKineticEnergy()[c],
              withD.velocity()[c].x(), plain.velocity()[c].x());
  EXPECT_GT(withD.turbulentKineticEnergy()[c], 1.05 * plain.turbulentKineticEnergy()[c]);
  // No Ergun resistance: the superficial velocity in the block stays within a few per cent of
  // the run without diameters (an Ergun resistance at d = 0.02 m would slow it far more).
  EXPECT_NEAR(withD.velocity()[c].x(), plain.velocity()[c].x(), 0.05 * plain.velocity()[c].x());
  std::stringstream ck;
  withD.save(ck);
  run(withD, 3);
  FlowSolver back(s, g);
  back.restore(ck);
  run(back, 3);
  const auto ka = withD.turbulentKineticEnergy(), kb = back.turbulentKineticEnergy();
  for (std::size_t q = 0; q < ka.size(); ++q) ASSERT_EQ(ka[q], kb[q]) << q;
  std::vector<double> bad(g.cellCount(), 0.02);
  bad[g.index(3, 2, 0)] = -0.01;
  try {
    withD.setParticleDiameter(bad);
    FAIL() << "expected a numerical error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    const std::string m = e.what();
    EXPECT_NE(m.find("particleDiameter"), std::string::npos) << m;
    EXPECT_NE(m.find("cell (3, 2, 0)"), std::string::npos) << m;
  }
}

// A one-cell-wide slot between two blocked boxes on the bed of a turbulent channel: its cells
// are stagnant (closed below and at both sides, so no net flow enters) and receive turbulence only
// by diffusion. Their smooth-wall treatment must keep nu_t at the wall law's value: with the
// sublayer test by y* = C_mu^(1/4) k^(1/2) y_p / nu (docs/cfd.md, "Walls") a wall cell's nu_t =
// C_mu k^2 / eps_p is at most max(kappa C_mu^(1/4) k^(1/2) y_p, C_mu^(1/2) 11^2 nu / 2). The
// velocity's y+ (0 in the slot) took eps_p = 2 nu k / y_p^2 instead, nu_t = C_mu k y_p^2 / (2 nu):
// 0.15 m^2/s in the slot, 390 times the channel's median (printed for comparison).
TEST(KEpsilon, StagnantSlotBetweenBlockedCellsKeepsTheWallLawEddyViscosity) {
  const GridSpec g = smallGrid();  // 40 x 12 cells of 0.05 x 0.02 m
  CfdSettings s = roughChannel();
  s.boundary[YMin].roughness = 0.01;
  s.boxes = {{Vec3(1.0, 0.0, -1), Vec3(1.1, 0.08, 1)}, {Vec3(1.15, 0.0, -1), Vec3(1.25, 0.08, 1)}};
  FlowSolver f(s, g);
  f.setInletVelocity(0.5);
  for (int n = 0; n < 400; ++n) f.advance(0.01);
  const auto k = f.turbulentKineticEnergy(), e = f.turbulentDissipation();
  const auto solid = f.solidMask();
  const double cmu = 0.09, kappa = 0.41, nu = 1e-6, yp = 0.5 * 0.05;  // slot walls: x faces
  std::vector<double> open;
  for (std::size_t q = 0; q < k.size(); ++q)
    if (!solid[q]) open.push_back(cmu * k[q] * k[q] / e[q]);
  std::nth_element(open.begin(), open.begin() + static_cast<long>(open.size() / 2), open.end());
  const double median = open[open.size() / 2];
  for (int j = 0; j < 4; ++j) {  // the slot: i = 22, y in [0, 0.08)
    const std::size_t q = g.index(22, j, 0);
    ASSERT_FALSE(solid[q]);
    ASSERT_TRUE(solid[g.index(21, j, 0)] && solid[g.index(23, j, 0)]);
    const double nut = cmu * k[q] * k[q] / e[q];
    const double bound = std::max(kappa * std::pow(cmu, 0.25) * std::sqrt(k[q]) * yp,
                                  0.5 * std::sqrt(cmu) * 121 * nu);
    std::printf(
        "slot cell j = %d: k %.4g m^2/s^2, nu_t %.4g m^2/s (wall-law bound %.4g, channel "
        "median %.4g)\n",
        j, k[q], nut, bound, median);
    EXPECT_LE(nut, 1.01 * bound) << "slot cell j = " << j;
  }
}
