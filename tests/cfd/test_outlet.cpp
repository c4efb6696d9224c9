// Inflow through a fixed-pressure outlet (backflow) and the speed limit that catches a runaway.
//
// A free-slip channel between two outlets, p = dp at x = 0 and p = 0 at x = L, carries a uniform
// flow without friction, so its speed U follows from the boundary pressures alone:
// - total-pressure backflow (the fluid drawn in at x = 0 comes from rest, face pressure
//   dp - rho U^2/2): rho L dU/dt = dp - rho U^2/2, U(t) = U_inf tanh(U_inf t / (2 L)) from rest,
//   U_inf = sqrt(2 dp / rho) (Bernoulli);
// - zero-gradient backflow (plain fixed pressure): rho L dU/dt = dp, U = dp t / (rho L) without
//   bound; the speed limit turns it into a numerical error naming the cell and the time.
// Tolerances: 1 % (backward Euler, dt / (2 L / U_inf) = 0.4 %; the linear growth is exact).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "armorflow/cfd/FlowSolver.hpp"
#include "armorflow/common/Error.hpp"

using namespace armorflow;
using namespace armorflow::cfd;

namespace {

constexpr double kL = 2.0, kH = 0.4, kDp = 50.0, kRho = 1000.0;

CfdSettings channelBetweenOutlets(bool totalPressure) {
  CfdSettings s;
  s.density = kRho;
  s.viscosity = 1e-3;
  s.gravity = Vec3::Zero();
  s.boundary[XMin].type = BoundaryType::Outlet;
  s.boundary[XMin].pressure = kDp;
  s.boundary[XMin].backflowTotalPressure = totalPressure;
  s.boundary[XMax].type = BoundaryType::Outlet;
  s.boundary[XMax].pressure = 0.0;
  s.boundary[YMin].type = BoundaryType::FreeSlip;
  s.boundary[YMax].type = BoundaryType::FreeSlip;
  s.transientTolerance = 1e-9;
  return s;
}

GridSpec channelGrid() {
  GridSpec g;
  g.counts = {20, 4, 1};
  g.spacing = Vec3(kL / 20, kH / 4, kH / 4);
  return g;
}

double meanSpeed(const FlowSolver& f) { return f.velocityAt(Vec3(0.5 * kL, 0.5 * kH, 0.0)).x(); }

}  // namespace

TEST(OutletBackflow, TotalPressureInflowFollowsBernoulliFromRest) {
  FlowSolver f(channelBetweenOutlets(true), channelGrid());
  const double uInf = std::sqrt(2.0 * kDp / kRho);  // 0.316 m/s
  const double tau = 2.0 * kL / uInf;               // 12.6 s
  const double dt = 0.05;
  const int steps = static_cast<int>(std::lround(tau / dt));
  for (int n = 0; n < steps; ++n) f.advance(dt);
  const double t = steps * dt;
  const double exact = uInf * std::tanh(uInf * t / (2.0 * kL));
  EXPECT_NEAR(meanSpeed(f), exact, 0.01 * exact) << "t = " << t << " s";
  for (int n = 0; n < 6 * steps; ++n) f.advance(4.0 * dt);
  EXPECT_NEAR(meanSpeed(f), uInf, 0.01 * uInf) << "developed";
  // The inflow face's static pressure is the total pressure less rho U^2 / 2: the interior,
  // without friction, sits at the outlet's 0 Pa.
  EXPECT_NEAR(f.pressureAt(Vec3(0.5 * kL, 0.5 * kH, 0.0)), 0.0, 0.01 * kDp);
}

TEST(OutletBackflow, ZeroGradientInflowAcceleratesWithoutBound) {
  FlowSolver f(channelBetweenOutlets(false), channelGrid());
  const double dt = 0.1;
  for (int n = 0; n < 40; ++n) f.advance(dt);
  const double exact = kDp * 40 * dt / (kRho * kL);  // 0.1 m/s, and growing
  EXPECT_NEAR(meanSpeed(f), exact, 0.01 * exact);
}

TEST(OutletBackflow, RunawayBeyondTheSpeedLimitIsANumericalErrorNamingCellAndTime) {
  // A wall at y = H moving at 0.01 m/s gives the reference speed: limit 10 x 0.01 = 0.1 m/s,
  // reached by the unbounded zero-gradient inflow at t = 0.1 rho L / dp = 4 s.
  CfdSettings s = channelBetweenOutlets(false);
  s.boundary[YMax].type = BoundaryType::Wall;
  s.boundary[YMax].wallVelocity = Vec3(0.01, 0.0, 0.0);
  s.speedLimit = 10.0;
  FlowSolver f(s, channelGrid());
  try {
    for (int n = 0; n < 60; ++n) f.advance(0.1);
    FAIL() << "expected a numerical error, speed " << meanSpeed(f) << " m/s";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    const std::string m = e.what();
    for (const char* part :
         {"field 'velocity-x'", "cell (", "cfd.speedLimit 10", "reference speed 0.01 m/s"})
      EXPECT_NE(m.find(part), std::string::npos) << part << " missing in: " << m;
    const auto at = m.find("at t = ");
    ASSERT_NE(at, std::string::npos) << m;
    const double t = std::stod(m.substr(at + 7));
    EXPECT_GT(t, 3.5) << m;  // the wall's drag slows the growth a little: not before 4 s
    EXPECT_LT(t, 4.6) << m;
  }
  // speedLimit 0 switches the check off: the same flow runs on.
  s.speedLimit = 0.0;
  FlowSolver g(s, channelGrid());
  for (int n = 0; n < 60; ++n) g.advance(0.1);
  EXPECT_GT(meanSpeed(g), 0.12);
}
