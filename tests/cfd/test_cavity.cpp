// Lid-driven cavity on 129 x 129 cells against Ghia, Ghia & Shin (1982), Tables I and II
// (shared/reference/*.csv; comparison as in the peer's compare_ghia.py, see CavityCase.hpp).
//  Re 1000: measured max |error| 0.011 (peer simpleFoam: 0.0107) -> tolerance 0.015.
//  Re 100:  measured max |error| 0.0087, all of it Ghia's: our extrema agree with the 1024^2
//           solution of Marchi, Suero & Araki (2009), J. Braz. Soc. Mech. Sci. Eng. 31:186-198
//           (u_min -0.2140, v_max 0.1796, v_min -0.2538) within 0.002 -> Ghia tolerance 0.012.
#include <gtest/gtest.h>

#include "CavityCase.hpp"

using namespace armorflow;
using namespace armorflow::cfd;

namespace {

CfdSettings tuned(int Re) {
  CfdSettings s = cavity::settings(Re);
  s.momentumSweeps = 8;
  s.velocityRelaxation = 0.95;
  return s;
}

}  // namespace

TEST(Cavity, Re1000Ghia129) {
  FlowSolver f(tuned(1000), cavity::grid2d(129));
  const auto r = f.solveSteady(5000, 1e-7);
  ASSERT_TRUE(r.converged);
  const auto e = cavity::compare(f, cavity::readGhia(ARMORFLOW_SHARED_DIR, 1000));
  RecordProperty("ghia_max_error", std::to_string(e.max));
  std::printf("Re 1000: %d iterations, %.2f s, Ghia max %.4f (u %.4f, v %.4f) rms %.4f at %s\n",
              r.iterations, r.wallSeconds, e.max, e.maxU, e.maxV, e.rms, e.worst.c_str());
  EXPECT_LT(e.max, 0.015);
  EXPECT_LT(e.rms, 0.006);
  // Mass conservation after convergence: |div u| h / U_lid.
  EXPECT_LT(f.maxDivergence() / 129.0, 1e-6);
}

TEST(Cavity, Re100Ghia129AndMarchi2009) {
  FlowSolver f(tuned(100), cavity::grid2d(129));
  const auto r = f.solveSteady(8000, 1e-7);
  ASSERT_TRUE(r.converged);
  const auto e = cavity::compare(f, cavity::readGhia(ARMORFLOW_SHARED_DIR, 100));
  std::printf("Re 100: %d iterations, %.2f s, Ghia max %.4f rms %.4f at %s\n", r.iterations,
              r.wallSeconds, e.max, e.rms, e.worst.c_str());
  EXPECT_LT(e.max, 0.012);
  // Extrema on the centrelines (sampled finely by trilinear interpolation).
  double umin = 1, vmin = 1, vmax = -1;
  for (int q = 0; q <= 2000; ++q) {
    const double s = q / 2000.0;
    umin = std::min(umin, f.velocityAt(Vec3(0.5, s, 0)).x());
    vmin = std::min(vmin, f.velocityAt(Vec3(s, 0.5, 0)).y());
    vmax = std::max(vmax, f.velocityAt(Vec3(s, 0.5, 0)).y());
  }
  EXPECT_NEAR(umin, -0.2140, 0.002);
  EXPECT_NEAR(vmax, 0.1796, 0.002);
  EXPECT_NEAR(vmin, -0.2538, 0.002);
  EXPECT_LT(f.maxDivergence() / 129.0, 1e-6);
}
