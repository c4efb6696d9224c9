// Rough-wall open-channel flow with the mixing-length model and rough-wall functions: the
// developed velocity profile follows the log law u/u* = (1/kappa) ln(y/z0). The slope of u over
// ln(y) in 0.1 < y/h < 0.7, with u* from the streamwise momentum balance u*^2 = -(h/rho) dp/dx,
// gives kappa = 0.41 within 5 % (reference README: rough-bed log law, z0 = ks/30).
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/cfd/FlowSolver.hpp"
#include "armorflow/cfd/TurbulenceModel.hpp"

using namespace armorflow;
using namespace armorflow::cfd;

TEST(TurbulenceModel, MixingLengthAndWallFunctionKernels) {
  EXPECT_DOUBLE_EQ(mixingLength(0.1, 0.41, 1.0), 0.41 * 0.1 * std::sqrt(0.9));
  // Rough wall: u* = kappa U / ln(y / z0) with z0 = ks/30.
  EXPECT_NEAR(wallFrictionVelocity(2.0, 0.05, 0.3, 1e-6, 0.41), 0.41 * 2.0 / std::log(5.0), 1e-12);
  // Smooth wall, log region: u/u* = ln(9.8 y u*/nu)/kappa is satisfied.
  const double us = wallFrictionVelocity(1.0, 0.01, 0.0, 1e-6, 0.41);
  EXPECT_NEAR(1.0 / us, std::log(9.8 * 0.01 * us / 1e-6) / 0.41, 1e-8);
}

TEST(TurbulenceModel, RoughWallChannelLogLawKappaWithin5Percent) {
  const double H = 1.0, L = 40.0, U = 1.0, ks = 0.05;
  CfdSettings s;
  s.turbulenceModel = "mixing-length";
  s.mixingLengthDelta = H;
  s.boundary[XMin].type = BoundaryType::Inlet;
  s.boundary[XMax].type = BoundaryType::Outlet;
  s.boundary[YMin].type = BoundaryType::Wall;
  s.boundary[YMin].roughness = ks;
  s.boundary[YMax].type = BoundaryType::FreeSlip;  // rigid-lid water surface
  s.inlet.profile = InletProfile::LogLaw;
  s.inlet.profileAxis = 1;
  s.inlet.roughness = ks;
  s.convectionScheme = "linear-upwind";
  GridSpec g;
  g.counts = {80, 20, 1};
  g.spacing = Vec3(L / 80, H / 20, H / 20);
  FlowSolver f(s, g);
  f.setInletVelocity(U);
  const auto r = f.solveSteady(6000, 1e-7);
  ASSERT_TRUE(r.converged) << r.momentumResidual << " " << r.continuityResidual;
  const double x0 = 0.6 * L, x1 = 0.9 * L;
  const double dpdx = (f.pressureAt(Vec3(x1, 0.5, 0)) - f.pressureAt(Vec3(x0, 0.5, 0))) / (x1 - x0);
  const double ustar = std::sqrt(-H / s.density * dpdx);
  // Least-squares slope of u over ln(y) at x = 0.8 L.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (int j = 0; j < 20; ++j) {
    const double y = (j + 0.5) * H / 20;
    if (y < 0.1 * H || y > 0.7 * H) continue;
    const double X = std::log(y), Y = f.velocityAt(Vec3(0.8 * L, y, 0)).x();
    sx += X;
    sy += Y;
    sxx += X * X;
    sxy += X * Y;
    ++n;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double kappa = ustar / slope;
  std::printf("u* = %.4f m/s, slope = %.4f m/s, kappa = %.4f, iterations %d\n", ustar, slope, kappa,
              r.iterations);
  EXPECT_NEAR(kappa, 0.41, 0.05 * 0.41);
  // Velocity fluctuation scale from k: u' = sqrt(2k/3) ~ u* near the bed (k = u*^2/sqrt(C_mu)).
  const auto up = f.velocityFluctuation();
  const double ratio = up[g.index(64, 2, 0)] / ustar;
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 2.0);
}
