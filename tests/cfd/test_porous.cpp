// Porous-medium terms of the volume-averaged equations: Ergun pressure drop through a fixed
// porous block, porosity safety (clamping, relaxation, a sudden jump), exact momentum-source
// accounting, and mass conservation with a porosity changing in time.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "armorflow/cfd/Ergun.hpp"
#include "armorflow/cfd/FlowSolver.hpp"
#include "armorflow/common/Error.hpp"

using namespace armorflow;
using namespace armorflow::cfd;

namespace {

CfdSettings channel() {
  CfdSettings s;
  s.gravity = Vec3(0, 0, -9.81);
  s.boundary[XMin].type = BoundaryType::Inlet;
  s.boundary[XMax].type = BoundaryType::Outlet;
  s.boundary[YMin].type = BoundaryType::FreeSlip;
  s.boundary[YMax].type = BoundaryType::FreeSlip;
  s.boundary[ZMin].type = BoundaryType::FreeSlip;
  s.boundary[ZMax].type = BoundaryType::FreeSlip;
  return s;
}

GridSpec grid(int nx, int ny, int nz, double L, double H) {
  GridSpec g;
  g.counts = {nx, ny, nz};
  g.spacing = Vec3(L / nx, H / ny, H / ny);
  return g;
}

}  // namespace

// Reference README check value: d = 8e-4 m, eps = 0.4, U = 1e-3 m/s -> 1338.867 Pa/m.
TEST(Ergun, CheckValueOfTheFormula) {
  EXPECT_NEAR(ergunPressureGradient(0.4, 8e-4, 1000.0, 1e-3, 1e-3), 1338.867, 1e-3);
}

// Steady flow through a 0.2 m porous block between free-slip walls; the pressure drop across it
// must match Ergun within 5 % (measured: < 0.5 %).
TEST(Ergun, PorousBlockPressureDropWithin5Percent) {
  for (const char* algo : {"simplec", "simple"}) {
    CfdSettings s = channel();
    s.porousZones.push_back({Vec3(0.4, -1, -1), Vec3(0.6, 1, 1), 0.4, 8e-4});
    if (std::string(algo) == "simple") {
      s.simplec = false;
      s.velocityRelaxation = 0.7;
      s.pressureRelaxation = 0.3;
    }
    FlowSolver f(s, grid(100, 4, 1, 1.0, 0.04));
    const double U = 1e-3;
    f.setInletVelocity(U);
    const auto r = f.solveSteady(5000, 1e-8);
    ASSERT_TRUE(r.converged) << algo;
    const double dp = f.pressureAt(Vec3(0.3, 0.02, 0)) - f.pressureAt(Vec3(0.7, 0.02, 0));
    const double expected = ergunPressureGradient(0.4, 8e-4, 1000.0, 1e-3, U) * 0.2;
    EXPECT_NEAR(dp, expected, 0.05 * expected) << algo;
    EXPECT_NEAR(dp, expected, 0.005 * expected) << algo << " (measured accuracy)";
    // Superficial velocity continuous: interstitial u = U/eps inside.
    EXPECT_NEAR(f.velocityAt(Vec3(0.5, 0.02, 0)).x(), U / 0.4, 1e-3 * U / 0.4);
  }
}

TEST(Porosity, ClampedValuesAreCountedAndZeroNeverCrashes) {
  CfdSettings s = channel();
  s.minPorosity = 0.1;
  const GridSpec g = grid(20, 10, 1, 1.0, 0.5);
  FlowSolver f(s, g);
  f.setInletVelocity(0.1);
  std::vector<double> eps(g.cellCount(), 1.0);
  eps[g.index(5, 5, 0)] = 0.0;
  eps[g.index(6, 5, 0)] = -0.3;
  eps[g.index(7, 5, 0)] = 0.05;
  const long w0 = f.logger().warningCount();
  f.setPorosity(eps, {});
  EXPECT_EQ(f.clampedPorosityCount(), 3);
  EXPECT_EQ(f.logger().warningCount(), w0 + 1);
  for (int n = 0; n < 20; ++n) f.advance(f.stableTimeStep());
  const auto e = f.porosity();
  EXPECT_GE(*std::min_element(e.begin(), e.end()), 0.1 - 1e-12);
  for (const auto& v : f.velocity()) ASSERT_TRUE(v.allFinite());
  std::vector<double> bad(g.cellCount(), 0.5);
  bad[3] = std::nan("");
  EXPECT_THROW(f.setPorosity(bad, {}), armorflow::Error);
}

// The paper's failure mode: many particles entering cells in one step. A jump from 1 to 0.2 in
// a block mid-channel is applied through the relaxation (0.1 s) and rate limit (1/s); the run
// stays bounded (|u| < 5 U everywhere) and mass-conservative (|div| < 1e-6 U/h).
TEST(Porosity, SuddenJumpInABlockStaysStable) {
  CfdSettings s = channel();
  s.boundary[YMin].type = BoundaryType::Wall;
  s.porosityRelaxationTime = 0.1;  // s
  s.maxPorosityRate = 1.0;         // 1/s
  s.transientTolerance = 1e-7;
  const GridSpec g = grid(60, 20, 1, 3.0, 1.0);
  FlowSolver f(s, g);
  const double U = 0.5;
  f.setInletVelocity(U);
  for (int n = 0; n < 10; ++n) f.advance(f.stableTimeStep());
  std::vector<double> eps(g.cellCount(), 1.0);
  for (int j = 0; j < 10; ++j)
    for (int i = 25; i < 35; ++i) eps[g.index(i, j, 0)] = 0.2;
  f.setPorosity(eps, {});
  double maxU = 0.0;
  for (int n = 0; n < 60; ++n) {
    const double dt = f.stableTimeStep();
    const auto r = f.advance(dt);
    EXPECT_TRUE(r.converged) << "step " << n;
    for (const auto& v : f.velocity()) maxU = std::max(maxU, v.norm());
    EXPECT_LT(f.maxDivergence(), 1e-6 * U / g.spacing.x()) << "step " << n;
  }
  EXPECT_LT(maxU, 5.0 * U);
  EXPECT_NEAR(f.porosity()[g.index(30, 5, 0)], 0.2, 0.02);  // target nearly reached
}

// Sum of the per-cell forces equals the total entered into the momentum equations (exactly,
// 1e-12 relative), and in a free-slip channel a uniform force is balanced by the pressure
// gradient: dp/dx = N_x / V (1e-6 relative).
TEST(MomentumSource, TotalEqualsGivenSumAndBalancesPressure) {
  CfdSettings s = channel();
  s.boxes.push_back({Vec3(0.45, 0.0, 0.0), Vec3(0.55, 0.1, 0.1)});
  const GridSpec g3 = grid(20, 8, 8, 1.0, 0.4);
  FlowSolver f3(s, g3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<Vec3> N(g3.cellCount());
  Vec3 sum(0, 0, 0);
  for (auto& v : N) {
    v = Vec3(U(rng), U(rng), U(rng));
    sum += v;
  }
  f3.setParticleMomentumSource(N);
  const Vec3 tot = f3.appliedMomentumSource() + f3.droppedMomentumSource();
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(tot[d], sum[d], 1e-12 * static_cast<double>(N.size()));
  // Only blocked cells lose their force.
  Vec3 inSolid(0, 0, 0);
  const auto mask = f3.solidMask();
  for (std::size_t c = 0; c < N.size(); ++c)
    if (mask[c]) inSolid += N[c];
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(f3.droppedMomentumSource()[d], inSolid[d], 1e-12);

  CfdSettings s2 = channel();
  const GridSpec g = grid(40, 4, 1, 1.0, 0.1);
  FlowSolver f(s2, g);
  f.setInletVelocity(0.2);
  const double nx = -2.0;  // N per cell
  f.setParticleMomentumSource(std::vector<Vec3>(g.cellCount(), Vec3(nx, 0, 0)));
  ASSERT_TRUE(f.solveSteady(2000, 1e-10).converged);
  const double dpdx =
      (f.pressureAt(Vec3(0.7125, 0.05, 0)) - f.pressureAt(Vec3(0.2125, 0.05, 0))) / 0.5;
  EXPECT_NEAR(dpdx, nx / g.cellVolume(), 1e-6 * std::abs(nx / g.cellVolume()));
}

// Mass conservation with a porosity field changing every step (d eps/dt in continuity).
TEST(MassConservation, DivergenceResidualWithMovingPorosity) {
  CfdSettings s = channel();
  s.porosityRelaxationTime = 0.0;
  s.maxPorosityRate = 1e6;
  s.transientTolerance = 1e-9;
  s.transientMaxOuter = 100;
  const GridSpec g = grid(40, 16, 1, 2.0, 0.8);
  FlowSolver f(s, g);
  f.setInletVelocity(0.3);
  std::vector<double> eps(g.cellCount(), 1.0);
  auto blob = [&](int n) {
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 40; ++i) {
        const double x = (i + 0.5) * 0.05 - 0.05 * n;
        eps[g.index(i, j, 0)] = 1.0 - 0.5 * std::exp(-std::pow((x - 0.8) / 0.2, 2));
      }
    f.setPorosity(eps, {});
  };
  blob(0);
  ASSERT_TRUE(f.solveSteady(2000, 1e-9).converged);
  for (int n = 1; n < 20; ++n) {
    blob(n);  // the porosity moves one cell (0.05 m) per step
    const auto r = f.advance(0.02);
    EXPECT_TRUE(r.converged);
    EXPECT_LT(f.maxDivergence(), 1e-7) << "step " << n;  // 1/s, relative to U/h = 6 1/s
  }
}
