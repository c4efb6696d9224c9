// The pressure a stone makes by moving (docs/flume.md, session 12): one sphere of the flume's
// Dn50 (0.109 m) dragged at a constant speed along x through still water on the flume's CFD grid
// (cells 0.10 x 0.0735 x 0.065 m, smaller than the stone), its porosity computed as the DEM
// service does (dem::computePorosity, "exact", Gaussian smoothing of width sigma), the CFD
// advanced once per coupling interval (8.26 ms, the flume's) with no drag source: what the fluid
// does is only the volume the stone displaces (the continuity equation's d eps / dt).
//
// Two cases: open water (the sphere alone), and a bed: the sphere sliding over the top of a
// simple-cubic bed of resting spheres of the same size (three layers, porosity 0.476), whose
// Di Felice drag the fluid feels semi-implicitly as in the flume runs (fluid::ParticleForceModel,
// momentumSourceOnGrid, dragCoefficientOnGrid), so that the displaced water has to pass through
// the pores. Printed per sigma: the pressure-gradient force -V grad p_d (model A,
// docs/forces.md) on the moving sphere (the component along its motion: median and largest
// magnitude) and on a stone at rest beside its path (open water: centre 1.2 D across; bed: the
// largest on the bed stones within 0.3 m of the moving sphere), and the largest |grad p_d| in
// the field.
// The reference is potential flow (Lamb 1932, sec. 92): a sphere in steady motion through an
// ideal fluid feels no net force (d'Alembert), and the pressure p = rho (grad phi . v) -
// rho |grad phi|^2 / 2 of phi = -R^3 (v . r) / (2 |r|^3) gives the neighbour's force, integrated
// here over its volume by the same trilinear interpolation of a cell-centred gradient.
//
// A third case puts the bed in a current (--inflow, m/s; 0 = skip) and compares the loads while
// the sphere moves with those of the last second before, at rest in its groove: what the stone's
// motion adds to the loads the flow already makes.
//
//   bench_moving_stone [--speed 0.8] [--sigma 0,0.05,0.109,0.15] [--inflow 1.0]
//                      [--cases steady,current,startstop,group] [--series FILE.csv]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "armorflow/cfd/FlowSolver.hpp"
#include "armorflow/dem/Porosity.hpp"
#include "armorflow/fluid/Interpolation.hpp"
#include "armorflow/fluid/MomentumExchange.hpp"
#include "armorflow/fluid/ParticleForceModel.hpp"

using namespace armorflow;

namespace {

constexpr double kRho = 1000.0;          // kg/m^3
constexpr double kDiameter = 0.109;      // m, Dn50 of CP90/250
constexpr double kInterval = 0.0082627;  // s, the flume's coupling interval

GridSpec flumeCells() {
  GridSpec g;
  g.origin = Vec3(0.0, 0.0, 0.0);
  g.spacing = Vec3(0.10, 0.0735, 0.065);
  g.counts = {30, 12, 12};  // 3.0 x 0.882 x 0.78 m, closed
  return g;
}

struct Figures {
  double alongMedian = 0, alongMax = 0;  // N, moving sphere, component along its motion
  double sideMax = 0;  // N, |force| on the stone beside the path (bed: any within 0.3 m)
  double gradMax = 0;  // Pa/m, largest |grad p_d| in the field
  double restSideMax = 0, restGradMax = 0;  // the same over the last second before the motion
  // Per coupling interval from the start of the motion (step 0) to the end: the force on the
  // (first) moving sphere along its motion (N), the largest on its neighbours at rest (N), and the
  // largest magnitude on any of the moving spheres (N).
  std::vector<double> alongSeries, sideSeries, groupSeries;
  std::vector<double> fieldSeries;  // Pa/m, the largest |grad p_d| in the field per interval
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

Vec3 gradientAt(const GridSpec& g, const std::vector<Vec3>& grad, const Vec3& x) {
  const auto s = fluid::stencilAt(g, x, fluid::InterpolationMethod::Trilinear);
  return s ? fluid::interpolate(*s, grad) : Vec3::Zero();
}

// Potential flow of a sphere of radius R at c moving with v: the pressure at x (Pa, p_d).
double potentialPressure(const Vec3& x, const Vec3& c, const Vec3& v, double R) {
  const Vec3 r = x - c;
  const double d = r.norm();
  if (d < R) return 0.0;
  const Vec3 gradPhi =
      -0.5 * R * R * R * (v / std::pow(d, 3) - 3.0 * v.dot(r) * r / std::pow(d, 5));
  return kRho * gradPhi.dot(v) - 0.5 * kRho * gradPhi.squaredNorm();
}

// Centres of a simple-cubic bed of touching spheres (diameter kDiameter), three layers on the
// floor, x in [0.3, 2.7] m, across the whole width.
std::vector<Vec3> cubicBed(const GridSpec& g) {
  std::vector<Vec3> c;
  const double R = 0.5 * kDiameter;
  for (int k = 0; k < 3; ++k)
    for (double y = R + 0.005; y + R < g.spacing.y() * g.counts[1]; y += kDiameter)
      for (double x = 0.3 + R; x + R < 2.7; x += kDiameter) c.emplace_back(x, y, R + k * kDiameter);
  return c;
}

// The moving spheres start at `movers` (all move together with the same velocity; the figures
// "along" are the first one's) and are balls 0 .. m-1; a bed (if any) follows at rest. `side`: the
// neighbour in open water (with a bed the neighbours are the bed stones within 0.3 m of a mover).
// inflow > 0: a current (inlet at x = 0, outlet at x = 3 m, free-slip lid) develops for 3 s over
// the bed with the sphere at rest at `start` before it moves. stopTail > 0: after 1 s at rest, the
// sphere starts at once; it stops at once at the end of its path and the fluid is followed for
// stopTail seconds more. maxRate: the CFD's limit of |d eps / dt| (1/s).
Figures run(double speed, double sigma, const std::vector<Vec3>& movers, const Vec3& side,
            double distance, const std::vector<Vec3>& bed, double inflow, double stopTail = 0.0,
            double maxRate = 2.0) {
  const GridSpec g = flumeCells();
  cfd::CfdSettings s;  // walls all round, laminar, the flume's porosity limits (min 0.1, 2 1/s)
  s.gravity = Vec3::Zero();
  s.maxPorosityRate = maxRate;
  if (inflow > 0.0) {
    s.boundary[cfd::XMin].type = cfd::BoundaryType::Inlet;
    s.boundary[cfd::XMax].type = cfd::BoundaryType::Outlet;
    s.boundary[cfd::ZMax].type = cfd::BoundaryType::FreeSlip;
  }
  cfd::FlowSolver cfd(s, g);
  cfd.setInletVelocity(inflow);
  dem::PorositySettings ps;
  ps.smoothingLength = sigma;
  fluid::ForceSettings fs;
  fs.interpolation = fluid::InterpolationMethod::Trilinear;  // as the flume configs
  fs.buoyancy = false;
  fluid::ParticleForceModel forces(fs);
  const double R = 0.5 * kDiameter, V = M_PI / 6.0 * std::pow(kDiameter, 3);
  const Vec3 vel(speed, 0.0, 0.0);
  const std::size_t m = movers.size(), n = m + bed.size();
  std::vector<Eigen::Vector3d> centre(n), velocity(n, Vec3::Zero());
  std::vector<double> radius(n, R);
  std::vector<fluid::ParticleState> states(n);
  for (std::size_t i = 0; i < n; ++i) {
    centre[i] = i < m ? movers[i] : bed[i - m];
    states[i] = {i, centre[i], Vec3::Zero(), Vec3::Zero(), V, kDiameter, 2650.0};
  }
  Figures f;
  std::vector<double> along;
  const int steps = static_cast<int>(std::ceil(distance / speed / kInterval));
  const int settle = steps / 5;  // the first fifth (start of the motion) not counted
  // Before the motion: 3 s for a current to develop; 1 s at rest before a start-stop, so that the
  // porosity of the stones appearing in the fluid at the first step (and the CFD's rate limit
  // of it) has settled before the sphere starts.
  const double before = inflow > 0.0 ? 3.0 : (stopTail > 0.0 ? 1.0 : 0.0);
  const int develop = static_cast<int>(std::ceil(before / kInterval));
  const int rest = static_cast<int>(std::ceil(1.0 / kInterval));
  const int tail = static_cast<int>(std::ceil(stopTail / kInterval));
  std::vector<fluid::ParticleForce> out;
  // The largest -V grad p_d on the stone beside the path (open water) or on any bed stone within
  // 0.3 m of a moving sphere.
  auto neighbourMax = [&](const std::vector<Vec3>& grad) {
    if (bed.empty()) return V * gradientAt(g, grad, side).norm();
    double largest = 0.0;
    for (std::size_t i = m; i < n; ++i)
      for (std::size_t j = 0; j < m; ++j)
        if ((centre[i] - centre[j]).norm() < 0.3) {
          largest = std::max(largest, V * gradientAt(g, grad, centre[i]).norm());
          break;
        }
    return largest;
  };
  for (int step = -develop; step <= steps + tail; ++step) {
    const bool moving = step >= 0 && step <= steps;
    for (std::size_t j = 0; j < m; ++j) {
      centre[j] = movers[j] + vel * (std::clamp(step, 0, steps) * kInterval);
      velocity[j] = moving ? vel : Vec3::Zero();
      states[j].position = centre[j];
      states[j].velocity = velocity[j];
    }
    dem::PorosityBalls balls;
    balls.centre = centre;
    balls.radius = radius;
    balls.ballVelocity = velocity;
    const auto p = dem::computePorosity(g, balls, ps);
    cfd.setPorosity(p.porosity, p.solidVelocity);
    if (bed.empty()) {
      cfd.setParticleMomentumSource(std::vector<Vec3>(g.cellCount(), Vec3::Zero()));
    } else {
      fluid::FlowField field;
      field.grid = g;
      field.gravity = Vec3::Zero();
      field.velocity = cfd.velocity();
      field.pressureGradient = cfd.pressureGradient();
      field.porosity = cfd.porosity();
      forces.compute(field, states, cfd.time(), kInterval, out);
      cfd.setParticleMomentumSource(fluid::momentumSourceOnGrid(g, states, out, fs.interpolation),
                                    fluid::dragCoefficientOnGrid(g, states, out, fs.interpolation));
    }
    cfd.advance(kInterval);
    const auto grad = cfd.pressureGradient();
    double fieldMax = 0.0;
    for (const auto& x : grad) fieldMax = std::max(fieldMax, x.norm());
    if (step < 0) {
      if (step >= -rest) {
        f.restSideMax = std::max(f.restSideMax, neighbourMax(grad));
        f.restGradMax = std::max(f.restGradMax, fieldMax);
      }
      continue;
    }
    const double a = -V * gradientAt(g, grad, centre[0]).dot(vel.normalized());
    f.alongSeries.push_back(a);
    f.sideSeries.push_back(neighbourMax(grad));
    double group = 0.0;
    for (std::size_t j = 0; j < m; ++j)
      group = std::max(group, V * gradientAt(g, grad, centre[j]).norm());
    f.groupSeries.push_back(group);
    f.fieldSeries.push_back(fieldMax);
    if (step < settle || !moving) continue;
    along.push_back(a);
    f.alongMax = std::max(f.alongMax, std::abs(a));
    f.sideMax = std::max(f.sideMax, f.sideSeries.back());
    f.gradMax = std::max(f.gradMax, fieldMax);
  }
  f.alongMedian = median(along);
  return f;
}

// The same figures of potential flow, sampled at the same moments: the neighbour's -V grad p by
// central differences (h = 1 mm) of the analytic pressure, and the largest |grad p| on a shell
// one cell width (0.0735 m) outside the sphere's surface.
Figures potential(double speed, const Vec3& start, const Vec3& side, double distance) {
  const double R = 0.5 * kDiameter, V = M_PI / 6.0 * std::pow(kDiameter, 3), h = 1e-3;
  const Vec3 vel(speed, 0.0, 0.0);
  Figures f;
  const int steps = static_cast<int>(std::ceil(distance / speed / kInterval));
  auto grad = [&](const Vec3& x, const Vec3& c) {
    Vec3 gp;
    for (int d = 0; d < 3; ++d) {
      Vec3 e = Vec3::Zero();
      e[d] = h;
      gp[d] = (potentialPressure(x + e, c, vel, R) - potentialPressure(x - e, c, vel, R)) / (2 * h);
    }
    return gp;
  };
  for (int n = steps / 5; n <= steps; ++n) {
    const Vec3 c = start + vel * (n * kInterval);
    f.sideMax = std::max(f.sideMax, V * grad(side, c).norm());
  }
  for (int t = 0; t < 64; ++t)
    for (int q = 0; q < 32; ++q) {
      const double th = M_PI * (q + 0.5) / 32, ph = 2 * M_PI * t / 64;
      const Vec3 dir(std::cos(th), std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph));
      f.gradMax = std::max(f.gradMax, grad(start + (R + 0.0735) * dir, start).norm());
    }
  return f;  // along: 0 by d'Alembert
}

// Start and stop: the sphere set in motion at once from rest (step 0), moved 0.4 m, stopped at
// once, the fluid followed 0.5 s more; in still water, alone and on the bed, with the flume's
// porosity rate limit (2 1/s) and without one (1e6 1/s). Printed: the largest force on the
// sphere against its motion after the start and along it after the stop, the impulse of each
// transient (the sum of force x interval over 0.25 s, less the steady motion's median force), and
// the largest force on a neighbour after the stop. Reference (potential flow, Lamb 1932 sec.
// 92): the fluid's momentum of a sphere in motion, the added mass C_a rho V v with C_a = 1/2,
// given back at the stop and taken at the start; spread over one coupling interval that impulse is
// a force of C_a rho V v / dt.
void startStop(double speed, const std::vector<double>& sigmas, const Vec3& start, const Vec3& side,
               const Vec3& bedStart, const std::vector<Vec3>& bed, std::FILE* series) {
  const double V = M_PI / 6.0 * std::pow(kDiameter, 3), distance = 0.4, tail = 0.5, window = 0.25;
  const double impulse = 0.5 * kRho * V * speed;
  std::printf(
      "start and stop at once (0 -> %.2f m/s, %.1f m, -> 0) in still water; added mass "
      "(potential flow): impulse %.3f N s, over one interval %.1f N\n",
      speed, distance, impulse, impulse / kInterval);
  std::printf("%-30s %12s %12s %12s %12s %14s\n", "case", "start: max", "start: impulse",
              "stop: max", "stop: impulse", "stop: beside");
  std::printf("%-30s %12s %12s %12s %12s %14s\n", "", "against (N)", "(N s)", "along (N)", "(N s)",
              "max |F| (N)");
  const int moveSteps = static_cast<int>(std::ceil(distance / speed / kInterval));
  const int w = static_cast<int>(std::ceil(window / kInterval));
  for (int onBed = 0; onBed < 2; ++onBed)
    for (double rate : {2.0, 1e6})
      for (double sigma : sigmas) {
        const Figures f = onBed
                              ? run(speed, sigma, {bedStart}, side, distance, bed, 0.0, tail, rate)
                              : run(speed, sigma, {start}, side, distance, {}, 0.0, tail, rate);
        const auto& a = f.alongSeries;
        double startMax = 0, startImp = 0, stopMax = 0, stopImp = 0, sideMax = 0;
        for (int k = 0; k < w && k < moveSteps; ++k) {
          startMax = std::max(startMax, -a[k]);
          startImp += (a[k] - f.alongMedian) * kInterval;
        }
        for (int k = moveSteps + 1; k <= moveSteps + w && k < static_cast<int>(a.size()); ++k) {
          stopMax = std::max(stopMax, a[k]);
          stopImp += a[k] * kInterval;
          sideMax = std::max(sideMax, f.sideSeries[k]);
        }
        char label[64];
        std::snprintf(label, sizeof label, "%s, rate %s, sigma %.3f", onBed ? "bed" : "open",
                      rate < 10 ? "2/s" : "none", sigma);
        std::printf("%-30s %12.3f %12.4f %12.3f %12.4f %14.3f\n", label, startMax, startImp,
                    stopMax, stopImp, sideMax);
        if (series)
          for (std::size_t k = 0; k < a.size(); ++k)
            std::fprintf(series, "%s,%g,%g,%zu,%.5f,%.5f,%.5f\n", onBed ? "bed" : "open", rate,
                         sigma, k, static_cast<double>(k) * kInterval, a[k], f.sideSeries[k]);
      }
}

// A patch of the layer sliding (session 15): K x K spheres on the bed's crests, in K neighbouring
// grooves and K along x, touching, set in motion together at once from rest, moved 0.4 m and
// stopped at once, in still water with the flume's porosity rate limit (2 1/s). Printed per K and
// sigma: the largest force on a moving sphere in the 0.25 s after the start and after the stop,
// the largest on a resting bed stone within 0.3 m of the patch over the whole motion and the stop,
// and the largest |grad p_d| in the field then. K = 1 is the startstop case's single stone on the
// bed.
void groupStartStop(double speed, const std::vector<double>& sigmas, const Vec3& bedStart,
                    const std::vector<Vec3>& bed, double weight) {
  const double distance = 0.4, tail = 0.5, window = 0.25;
  std::printf(
      "a patch of K x K stones sliding together on the bed (0 -> %.2f m/s at once, %.1f m, -> 0 "
      "at once), still water, rate limit 2/s; submerged weight of one stone %.1f N\n",
      speed, distance, weight);
  std::printf("%-24s %12s %12s %16s %14s\n", "patch", "start: max", "stop: max", "bed: max |F|",
              "max |grad p|");
  std::printf("%-24s %12s %12s %16s %14s\n", "", "mover (N)", "mover (N)", "moving+stop (N)",
              "(Pa/m)");
  const int moveSteps = static_cast<int>(std::ceil(distance / speed / kInterval));
  const int w = static_cast<int>(std::ceil(window / kInterval));
  for (int k : {1, 2, 3, 4})
    for (double sigma : sigmas) {
      std::vector<Vec3> movers;
      for (int a = 0; a < k; ++a)    // grooves across, centred on bedStart's
        for (int b = 0; b < k; ++b)  // along the flow, touching
          movers.push_back(bedStart + Vec3(b * kDiameter, (a - (k - 1) / 2) * kDiameter, 0.0));
      const Figures f = run(speed, sigma, movers, Vec3::Zero(), distance, bed, 0.0, tail, 2.0);
      double startMax = 0, stopMax = 0, sideMax = 0, fieldMax = 0;
      for (std::size_t i = 0; i < f.groupSeries.size(); ++i) {
        const int step = static_cast<int>(i);
        if (step < w) startMax = std::max(startMax, f.groupSeries[i]);
        if (step > moveSteps && step <= moveSteps + w)
          stopMax = std::max(stopMax, f.groupSeries[i]);
        if (step <= moveSteps + w) {
          sideMax = std::max(sideMax, f.sideSeries[i]);
          fieldMax = std::max(fieldMax, f.fieldSeries[i]);
        }
      }
      char label[64];
      std::snprintf(label, sizeof label, "K %d (%2zu stones), sigma %.3f", k, movers.size(), sigma);
      std::printf("%-24s %12.3f %12.3f %16.3f %14.0f\n", label, startMax, stopMax, sideMax,
                  fieldMax);
    }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pressure force of a stone moving through still water, per porosity smoothing"};
  double speed = 0.8;
  std::vector<double> list{0.0, 0.05, 0.109, 0.15};
  double inflow = 1.0;
  std::vector<std::string> cases{"steady", "current", "startstop", "group"};
  app.add_option("--cases", cases,
                 "which cases: steady (open water and bed), current, startstop, group "
                 "(comma-separated)")
      ->delimiter(',')
      ->check(CLI::IsMember({"steady", "current", "startstop", "group"}));
  app.add_option("--inflow", inflow, "m/s, bulk velocity of the current over the bed (third case)")
      ->check(CLI::Range(0.0, 3.0));
  app.add_option("--speed", speed, "m/s, the sphere's speed along x")->check(CLI::Range(0.01, 5.0));
  app.add_option("--sigma", list, "m, smoothing lengths (comma-separated; 0 = none)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 10.0));  // as dem.porosity.smoothing_length
  std::string seriesFile;
  app.add_option("--series", seriesFile,
                 "CSV file for the start-stop case's force series (per coupling interval)");
  CLI11_PARSE(app, argc, argv);
  auto wanted = [&](const std::string& name) {
    return std::find(cases.begin(), cases.end(), name) != cases.end();
  };
  // Path along x at mid-depth, off the cell centres; the stone at rest beside it 1.2 D across.
  const Vec3 start(0.8, 0.41, 0.37), side(1.5, 0.41 + 1.2 * kDiameter, 0.37);
  const double distance = 1.4;  // m
  // Over the bed: sliding on the top layer's crests, between two rows.
  const auto bed = cubicBed(flumeCells());
  const double top = 2.5 * kDiameter;                             // top layer's centre height
  const double rowY = 0.5 * kDiameter + 0.005 + 3.5 * kDiameter;  // between rows 3 and 4
  const Vec3 bedStart(0.8, rowY, top + 0.5 * std::sqrt(3.0) * kDiameter);  // touching both rows
  // One row of the table: sigma, then the moving sphere's, the neighbours' and the field's figures.
  auto row = [](double sigma, const Figures& f, bool withRest) {
    char label[64];
    std::snprintf(label, sizeof label, "exact, sigma %.3f m", sigma);
    std::printf("%-22s %14.3f %14.3f %16.3f %14.0f", label, f.alongMedian, f.alongMax, f.sideMax,
                f.gradMax);
    if (withRest) std::printf(" %16.3f %14.0f", f.restSideMax, f.restGradMax);
    std::printf("\n");
  };
  const double W = (2650.0 - kRho) * 9.81 * M_PI / 6.0 * std::pow(kDiameter, 3);
  std::printf(
      "sphere D = %.3f m at %.2f m/s along x through still water, flume cells 0.10 x "
      "0.0735 x 0.065 m, coupling interval %.4f s; submerged weight %.1f N (2650 kg/m^3)\n",
      kDiameter, speed, kInterval, W);
  if (wanted("steady")) {
    std::printf("%-22s %14s %14s %16s %14s\n", "porosity", "moving: median", "moving: max",
                "beside: max", "max |grad p|");
    std::printf("%-22s %14s %14s %16s %14s\n", "", "along (N)", "|along| (N)", "|F| (N)", "(Pa/m)");
    const Figures ref = potential(speed, start, side, distance);
    std::printf("%-22s %14.3f %14.3f %16.3f %14.0f\n", "potential flow", 0.0, 0.0, ref.sideMax,
                ref.gradMax);
    for (double sigma : list)
      row(sigma, run(speed, sigma, {start}, side, distance, {}, 0.0), false);
    std::printf(
        "over a bed of %zu resting spheres (simple cubic, 3 layers, porosity 0.476), "
        "sliding on the top layer between two rows:\n",
        bed.size());
    for (double sigma : list)
      row(sigma, run(speed, sigma, {bedStart}, side, distance, bed, 0.0), false);
  }
  if (wanted("current") && inflow > 0.0) {
    std::printf(
        "the same bed in a current of %.2f m/s (bulk, inlet at x = 0), developed for 3 s "
        "with the sphere at rest in its groove; at rest = the last second before it "
        "moves:\n",
        inflow);
    std::printf("%-22s %14s %14s %16s %14s %16s %14s\n", "porosity", "moving: median",
                "moving: max", "bed stones: max", "max |grad p|", "at rest: stones",
                "at rest: grad p");
    for (double sigma : list)
      row(sigma, run(speed, sigma, {bedStart}, side, distance, bed, inflow), true);
  }
  if (wanted("startstop")) {
    std::FILE* out = nullptr;
    if (!seriesFile.empty()) {
      out = std::fopen(seriesFile.c_str(), "w");
      if (!out) {
        std::fprintf(stderr, "bench_moving_stone: --series %s: cannot write the file\n",
                     seriesFile.c_str());
        return 2;
      }
      std::fprintf(out, "case,max_rate_per_s,sigma_m,step,t_s,along_N,beside_N\n");
    }
    startStop(speed, list, start, side, bedStart, bed, out);
    if (out) std::fclose(out);
  }
  if (wanted("group")) groupStartStop(speed, list, bedStart, bed, W);
  return 0;
}
