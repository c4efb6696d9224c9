// Facade behaviour: checkpoints (restored run reproduces to 1e-12 relative), probes (trilinear,
// exact for linear fields), stable time step, numerical-error reporting and the config binding.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "armorflow/cfd/CfdConfig.hpp"
#include "armorflow/cfd/FlowSolver.hpp"
#include "armorflow/common/Error.hpp"

using namespace armorflow;
using namespace armorflow::cfd;

namespace {

CfdSettings channel() {
  CfdSettings s;
  s.boundary[XMin].type = BoundaryType::Inlet;
  s.boundary[XMax].type = BoundaryType::Outlet;
  s.boundary[YMin].type = BoundaryType::Wall;
  s.boundary[YMax].type = BoundaryType::FreeSlip;
  s.boundary[ZMin].type = BoundaryType::Wall;
  s.boundary[ZMax].type = BoundaryType::FreeSlip;
  s.probes = {{"030-080", Vec3(0.3, 0.08, 0.05)}, {"inlet", Vec3(0.01, 0.1, 0.05)}};
  return s;
}

GridSpec grid3() {
  GridSpec g;
  g.counts = {24, 10, 6};
  g.spacing = Vec3(0.05, 0.02, 0.02);
  return g;
}

void drive(FlowSolver& f, int steps) {
  const auto& g = f.grid();
  for (int n = 0; n < steps; ++n) {
    std::vector<double> eps(g.cellCount(), 1.0);
    std::vector<Vec3> N(g.cellCount(), Vec3::Zero());
    for (int k = 0; k < 6; ++k)
      for (int j = 0; j < 4; ++j)
        for (int i = 8 + n % 3; i < 12; ++i) {
          eps[g.index(i, j, k)] = 0.5;
          N[g.index(i, j, k)] = Vec3(-1e-3, 0, 2e-4);
        }
    f.setPorosity(eps, {});
    f.setParticleMomentumSource(N);
    f.advance(0.01);
  }
}

}  // namespace

TEST(Checkpoint, RestoredRunReproducesTo1e12) {
  CfdSettings s = channel();
  s.turbulenceModel = "mixing-length";
  s.boundary[YMin].roughness = 0.01;
  FlowSolver a(s, grid3());
  a.setInletVelocity(0.3);
  drive(a, 4);
  std::stringstream ck;
  a.save(ck);
  drive(a, 4);
  FlowSolver b(s, grid3());
  b.restore(ck);
  EXPECT_DOUBLE_EQ(b.time(), 0.04);
  EXPECT_EQ(b.inletVelocity(), 0.3);
  drive(b, 4);
  const auto ua = a.velocity(), ub = b.velocity();
  const auto pa = a.pressure(), pb = b.pressure();
  double du = 0, umax = 0, dp = 0, pmax = 0;
  for (std::size_t i = 0; i < ua.size(); ++i) {
    du = std::max(du, (ua[i] - ub[i]).norm());
    umax = std::max(umax, ua[i].norm());
    dp = std::max(dp, std::abs(pa[i] - pb[i]));
    pmax = std::max(pmax, std::abs(pa[i]));
  }
  EXPECT_LE(du, 1e-12 * umax);
  EXPECT_LE(dp, 1e-12 * pmax);
  // A checkpoint of another grid is refused with a message naming the mismatch.
  GridSpec other = grid3();
  other.counts[0] = 12;
  FlowSolver c(s, other);
  std::stringstream ck2;
  a.save(ck2);
  try {
    c.restore(ck2);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("counts[0]"), std::string::npos) << e.what();
  }
}

// Linear fields are reproduced exactly by the trilinear probes (1e-9 relative): in a free-slip
// channel with a uniform body force the pressure is linear in x and the velocity uniform.
TEST(Probes, TrilinearExactForLinearFieldsAndRecordedEveryStep) {
  CfdSettings s;
  s.boundary[XMin].type = BoundaryType::Inlet;
  s.boundary[XMax].type = BoundaryType::Outlet;
  s.boundary[YMin].type = BoundaryType::FreeSlip;
  s.boundary[YMax].type = BoundaryType::FreeSlip;
  s.probes = {{"a", Vec3(0.4321, 0.037, 0)}, {"b", Vec3(0.6789, 0.011, 0)}};
  GridSpec g;
  g.counts = {40, 4, 1};
  g.spacing = Vec3(0.025, 0.025, 0.025);
  FlowSolver f(s, g);
  f.setInletVelocity(0.2);
  f.setParticleMomentumSource(std::vector<Vec3>(g.cellCount(), Vec3(-1e-3, 0, 0)));
  ASSERT_TRUE(f.solveSteady(2000, 1e-11).converged);
  const double slope = -1e-3 / g.cellVolume();
  const auto p = f.sampleProbes();
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].name, "a");
  EXPECT_NEAR(p[1].pressure - p[0].pressure, slope * (0.6789 - 0.4321), 1e-9 * std::abs(slope));
  EXPECT_NEAR(p[0].velocity.x(), 0.2, 1e-9);
  const std::size_t before = f.probeHistory().size();
  f.advance(0.01);
  f.advance(0.01);
  EXPECT_EQ(f.probeHistory().size(), before + 4);
  EXPECT_DOUBLE_EQ(f.probeHistory().back().time, 0.02);
  // Off (as the CFD service runs it): cleared, and nothing recorded by later steps.
  f.setProbeHistoryEnabled(false);
  EXPECT_TRUE(f.probeHistory().empty());
  f.advance(0.01);
  EXPECT_TRUE(f.probeHistory().empty());
  EXPECT_EQ(f.sampleProbes().size(), 2u);
}

// The probes carry the modelled k: at a cell centre it is that cell's k (1e-12 relative), between
// centres the trilinear mean; a laminar solver reports none.
TEST(Probes, CarryTheModelledKOfKEpsilon) {
  CfdSettings s = channel();
  s.turbulenceModel = "k-epsilon";
  const GridSpec g = grid3();
  const Vec3 centre = g.cellCentre(6, 4, 2);
  const Vec3 between = 0.5 * (g.cellCentre(6, 4, 2) + g.cellCentre(7, 4, 2));
  s.probes = {{"centre", centre}, {"between", between}};
  FlowSolver f(s, g);
  EXPECT_TRUE(f.hasTurbulentKineticEnergy());
  f.setInletVelocity(0.3);
  for (int n = 0; n < 5; ++n) f.advance(0.01);
  const auto k = f.turbulentKineticEnergy();
  const auto p = f.sampleProbes();
  ASSERT_EQ(p.size(), 2u);
  const double k0 = k[g.index(6, 4, 2)], k1 = k[g.index(7, 4, 2)];
  ASSERT_GT(k0, 0.0);
  EXPECT_NEAR(p[0].k, k0, 1e-12 * k0);
  EXPECT_NEAR(p[1].k, 0.5 * (k0 + k1), 1e-12 * k0);
  CfdSettings lam = channel();
  FlowSolver l(lam, g);
  EXPECT_FALSE(l.hasTurbulentKineticEnergy());
}

TEST(StableTimeStep, CourantAndViscousLimits) {
  CfdSettings s = channel();
  s.courant = 0.5;
  FlowSolver f(s, grid3());
  f.setInletVelocity(2.0);
  // Courant: 0.5 / (2/0.05 + 2/0.02 + 2/0.02) with the inlet speed in every direction.
  EXPECT_NEAR(f.stableTimeStep(), 0.5 / (2 / 0.05 + 2 / 0.02 + 2 / 0.02), 1e-12);
  CfdSettings v = channel();
  v.viscosity = 10.0;  // nu = 1e-2 m^2/s: viscous limit 0.5 / (nu sum 1/h^2)
  FlowSolver g(v, grid3());
  EXPECT_NEAR(g.stableTimeStep(), 0.5 / (1e-2 * (400.0 + 2500.0 + 2500.0)), 1e-12);
  // What sets it (stableTimeStepLimit, logged by the CFD service when its sub-steps grow).
  const auto li = f.stableTimeStepLimit();
  EXPECT_EQ(li.by, "inlet");
  EXPECT_EQ(li.dt, f.stableTimeStep());
  EXPECT_NEAR(li.value, 2 / 0.05 + 2 / 0.02 + 2 / 0.02, 1e-9);
  const auto lv = g.stableTimeStepLimit();
  EXPECT_EQ(lv.by, "viscous");
  EXPECT_NEAR(lv.value, 1e-2, 1e-15);  // nu_eff, m^2/s
  EXPECT_EQ(lv.cell[0], -1);           // uniform nu_eff: no cell sets it
  f.setInletVelocity(0.0);             // flow stopped: bounded by maxTimeStep
  EXPECT_LE(f.stableTimeStep(), s.maxTimeStep);
  EXPECT_EQ(f.stableTimeStepLimit().by, "max");
}

TEST(NumericalErrors, NameFieldCellAndTime) {
  CfdSettings s = channel();
  FlowSolver f(s, grid3());
  f.setInletVelocity(0.1);
  f.setTime(12.5);
  std::vector<Vec3> N(grid3().cellCount(), Vec3::Zero());
  N[grid3().index(5, 5, 3)] = Vec3(1e305, 0, 0);
  f.setParticleMomentumSource(N);
  try {
    for (int n = 0; n < 3; ++n) f.advance(1e-3);
    FAIL() << "expected a numerical error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    const std::string m = e.what();
    EXPECT_NE(m.find("field '"), std::string::npos) << m;
    EXPECT_NE(m.find("cell ("), std::string::npos) << m;
    EXPECT_NE(m.find("t = 12.5"), std::string::npos) << m;
  }
  EXPECT_THROW(f.setInletVelocity(std::nan("")), Error);
  EXPECT_THROW(f.advance(-1.0), Error);
}

TEST(Config, DefaultsValidAndBadValuesNamed) {
  config::Schema schema;
  declareCfdConfig(schema);
  const auto good = config::Document::fromString(
      "boundary:\n  xmin: {type: inlet}\n  xmax: {type: outlet, pressure: 0, backflow: "
      "zero-gradient}\n"
      "  ymax: {type: free-slip}\ninlet: {velocity: 1.2, profile: log, profileAxis: y, "
      "roughness: 0.25}\nprobes:\n  - {name: '030-080', position: [1.0, 0.3, 0.8]}\n"
      "obstacles:\n  prisms:\n    - {xMin: 0, xMax: 4, yz: [0, 0, 1.3, 0, 0, 1.3]}\n"
      "porousZones:\n  - {min: [1, 0, 0], max: [2, 1, 1], porosity: 0.45, grainDiameter: 0.109}\n",
      "good.yaml");
  config::validateOrThrow(good, schema);
  const CfdSettings s = readCfdSettings(config::Config(good, schema));
  EXPECT_EQ(s.boundary[XMin].type, BoundaryType::Inlet);
  EXPECT_FALSE(s.boundary[XMax].backflowTotalPressure);
  EXPECT_TRUE(s.boundary[YMax].backflowTotalPressure);  // the default
  EXPECT_DOUBLE_EQ(s.speedLimit, 10.0);
  EXPECT_EQ(s.inlet.profile, InletProfile::LogLaw);
  EXPECT_EQ(s.inlet.profileAxis, 1);
  EXPECT_DOUBLE_EQ(s.density, 1000.0);
  EXPECT_DOUBLE_EQ(s.viscosity, 1e-3);
  ASSERT_EQ(s.prisms.size(), 1u);
  EXPECT_DOUBLE_EQ(s.prisms[0].yz[1][0], 1.3);
  EXPECT_DOUBLE_EQ(s.porousZones[0].grainDiameter, 0.109);
  EXPECT_EQ(s.probes[0].name, "030-080");
  for (const auto& k : schema.keys()) {
    EXPECT_FALSE(k.doc.empty()) << k.key;
  }

  const auto bad = config::Document::fromString(
      "scheme: {convection: quik}\nsolver: {pressure: gamg}\nfluid: {density: -1}\n"
      "porosity: {min: 2}\nboundary: {xmax: {backflow: reflect}}\nspeedLimit: -1\n",
      "bad.yaml");
  try {
    config::validateOrThrow(bad, schema);
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.code(), ExitCode::Config);
    for (const char* k :
         {"scheme.convection", "quick", "solver.pressure", "mgcg", "fluid.density", "porosity.min",
          "boundary.xmax.backflow", "reflect", "total-pressure", "speedLimit"})
      EXPECT_NE(m.find(k), std::string::npos) << k << " missing in: " << m;
  }
  const auto cross = config::Document::fromString(
      "boundary: {xmin: {type: inlet}}\ninlet: {profile: power, profileAxis: x}\n", "cross.yaml");
  config::validateOrThrow(cross, schema);
  EXPECT_THROW(readCfdSettings(config::Config(cross, schema)), Error);
}

// Found by the standalone fuzz driver (fuzz_run_settings_standalone -seed=7, mutation 18578 of
// configs/default.yaml): a prism corner written "0x10" passed validation (std::stod reads it as
// 16) and then threw YAML::TypedBadConversion out of readCfdSettings (yaml-cpp's as<double>()).
TEST(Obstacles, PrismCornerIsReadAsValidationReadsIt) {
  config::Schema schema;
  declareCfdConfig(schema);
  const auto doc = config::Document::fromString(
      "obstacles:\n  prisms:\n    - {xMin: 0.0, xMax: 0.6, yz: [0.0, 0.0, 0.6, 0.0, 0.2, 0x10]}\n",
      "hex.yaml");
  config::validateOrThrow(doc, schema);
  const CfdSettings s = readCfdSettings(config::Config(doc, schema));
  ASSERT_EQ(s.prisms.size(), 1u);
  EXPECT_EQ(s.prisms[0].yz[1][0], 0.6);
  EXPECT_EQ(s.prisms[0].yz[2][0], 0.2);
  EXPECT_EQ(s.prisms[0].yz[2][1], 16.0);
}

// A ramped prism (the revetment core with ramps, docs/revetment.md): the blocked cells are
// exactly the cells whose centre lies in the section scaled by s(x) about (y, z) = (0, 0), with
// s rising 0 -> 1 over rampUpstream and falling 1 -> 0 over rampDownstream; ramps longer than
// the prism are refused naming the key and the values.
TEST(Obstacles, RampedPrismBlocksTheScaledSection) {
  config::Schema schema;
  declareCfdConfig(schema);
  const auto doc = config::Document::fromString(
      "obstacles:\n  prisms:\n    - {xMin: 0.0, xMax: 2.0, rampUpstream: 0.5, rampDownstream: 1.0,"
      " yz: [0, 0, 0.8, 0, 0, 0.5]}\n",
      "ramp.yaml");
  config::validateOrThrow(doc, schema);
  const CfdSettings s = readCfdSettings(config::Config(doc, schema));
  ASSERT_EQ(s.prisms.size(), 1u);
  EXPECT_DOUBLE_EQ(s.prisms[0].scaleAt(0.25), 0.5);
  EXPECT_DOUBLE_EQ(s.prisms[0].scaleAt(0.75), 1.0);
  EXPECT_DOUBLE_EQ(s.prisms[0].scaleAt(1.75), 0.25);
  EXPECT_DOUBLE_EQ(s.prisms[0].scaleAt(2.5), 0.0);
  GridSpec g;
  g.origin = Vec3(-0.5, 0.0, 0.0);
  g.counts = {30, 10, 10};
  g.spacing = Vec3(0.1, 0.1, 0.06);
  FlowSolver f(s, g);
  const auto mask = f.solidMask();
  int blocked = 0, expected = 0;
  for (int k = 0; k < g.counts[2]; ++k)
    for (int j = 0; j < g.counts[1]; ++j)
      for (int i = 0; i < g.counts[0]; ++i) {
        const Vec3 c = g.cellCentre(i, j, k);
        const double sc = s.prisms[0].scaleAt(c.x());
        // Inside the right triangle with legs 0.8 sc (y) and 0.5 sc (z).
        const bool in = sc > 0 && c.y() / (0.8 * sc) + c.z() / (0.5 * sc) <= 1.0;
        expected += in;
        blocked += mask[g.index(i, j, k)];
        EXPECT_EQ(mask[g.index(i, j, k)] != 0, in) << i << " " << j << " " << k;
      }
  EXPECT_GT(expected, 40);
  EXPECT_EQ(blocked, expected);
  const auto bad = config::Document::fromString(
      "obstacles:\n  prisms:\n    - {xMin: 0.0, xMax: 1.0, rampUpstream: 0.6, rampDownstream: 0.6,"
      " yz: [0, 0, 0.8, 0, 0, 0.5]}\n",
      "badramp.yaml");
  try {
    readCfdSettings(config::Config(bad, schema));
    FAIL() << "expected a config error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    const std::string m = e.what();
    EXPECT_NE(m.find("rampUpstream 0.6 m"), std::string::npos) << m;
    EXPECT_NE(m.find("ramps no longer than the prism"), std::string::npos) << m;
  }
}
