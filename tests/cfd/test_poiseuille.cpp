// Plane Poiseuille flow: developed laminar channel flow between no-slip walls.
// Analytic: u(y) = 6 U (y/H)(1 - y/H), dp/dx = -12 mu U / H^2.
// Tolerance: 1 % of the centreline velocity (1.5 U) with 16 cells across; 1 % on dp/dx.
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/cfd/FlowSolver.hpp"

using namespace armorflow;
using namespace armorflow::cfd;

namespace {

CfdSettings channelSettings() {
  CfdSettings s;
  s.density = 1000.0;
  s.viscosity = 1.0;  // Pa s -> Re = rho U H / mu = 1
  s.gravity = Vec3::Zero();
  s.boundary[XMin].type = BoundaryType::Inlet;
  s.boundary[XMax].type = BoundaryType::Outlet;
  s.boundary[YMin].type = BoundaryType::Wall;
  s.boundary[YMax].type = BoundaryType::Wall;
  return s;
}

}  // namespace

TEST(Poiseuille, DevelopedProfileWithin1Percent) {
  const double H = 1.0, L = 4.0, U = 1.0e-3;
  GridSpec g;
  g.counts = {64, 16, 1};
  g.spacing = Vec3(L / 64, H / 16, H / 16);
  for (const char* scheme : {"quick", "upwind"}) {
    CfdSettings s = channelSettings();
    s.convectionScheme = scheme;
    FlowSolver f(s, g);
    f.setInletVelocity(U);
    const auto r = f.solveSteady(5000, 1e-9);
    ASSERT_TRUE(r.converged) << scheme;
    double maxErr = 0.0;
    for (int j = 0; j < 16; ++j) {
      const double y = (j + 0.5) * H / 16;
      const double exact = 6.0 * U * (y / H) * (1.0 - y / H);
      const double got = f.velocityAt(Vec3(3.5, y, 0.0)).x();
      maxErr = std::max(maxErr, std::abs(got - exact));
    }
    EXPECT_LT(maxErr, 0.01 * 1.5 * U) << scheme << ": max profile error " << maxErr;
    const double dpdx = (f.pressureAt(Vec3(3.5, 0.5, 0)) - f.pressureAt(Vec3(2.5, 0.5, 0))) / 1.0;
    const double exact = -12.0 * s.viscosity * U / (H * H);
    EXPECT_NEAR(dpdx, exact, 0.01 * std::abs(exact)) << scheme;
    EXPECT_LT(f.maxDivergence(), 1e-7 * U / g.spacing.x());
  }
}
