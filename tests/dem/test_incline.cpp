// Bodies on an incline (the plane z = 0 with gravity tilted by θ about y, so "down-slope" is +x).
//  * A clump of two overlapping balls lying along the slope cannot roll: it stays put iff
//    tan θ ≤ μ, and slides with a = g (sin θ − μ cos θ) otherwise (tolerance 2 %).
//  * A sphere with rolling resistance (rrlinear, wall contact R̄ = R) stays put iff tan θ ≤ μ_r
//    (μ_r < μ), and otherwise rolls with a = g (sin θ − μ_r cos θ) / (1 + I/(m R²)) = … / 1.4
//    (tolerance 2 %).
//  * A sphere rolling on a level plane at v0 stops after s = v0² / (2 · (5/7) μ_r g)
//    (tolerance 3 %).
// "Stays put" = moves less than 1e-4 m (the shear spring's creep is m g sin θ / k_s ~ 1e-6 m).
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/Scene.hpp"

using namespace armorflow::dem;

namespace {

constexpr double kG = 9.81, kR = 0.01, kRho = 2500.0;

std::unique_ptr<Scene> inclineScene(double thetaDeg, double mu, double muRoll) {
  const double th = thetaDeg * M_PI / 180.0;
  auto s = std::make_unique<Scene>();
  s->setGravity(Vec3(kG * std::sin(th), 0.0, -kG * std::cos(th)));
  const ContactParams p{1e5, 1e5, mu, 0.3, 0.3, muRoll};
  s->setContactModel(makeContactModel("linear", p, p, muRoll > 0.0));
  s->setSkin(0.002);
  s->setTimeStep(2e-5);
  s->addPlane(Vec3::Zero(), Vec3(0, 0, 1));
  return s;
}

// The dimer: two balls r = kR whose centres are 1.6 r apart along x (tipping needs
// tan θ > 0.8 r / r = 0.8, beyond every angle tested).
double dimerTravel(double thetaDeg, double mu, double t, double& accel) {
  auto s = inclineScene(thetaDeg, mu, 0.0);
  const RigidShape dimer = RigidShape::clump(
      {BallSpec{Vec3(-0.8 * kR, 0, 0), kR}, BallSpec{Vec3(0.8 * kR, 0, 0), kR}}, kRho);
  s->addBody(dimer, Vec3(0, 0, kR - 1e-6));
  s->advance(static_cast<long>(0.05 / s->timeStep()));  // settle the normal contact
  const double x0 = s->bodies().position[0].x();
  const double v0 = s->bodies().velocity[0].x();
  const long n = static_cast<long>(t / s->timeStep());
  s->advance(n);
  accel = (s->bodies().velocity[0].x() - v0) / (static_cast<double>(n) * s->timeStep());
  return s->bodies().position[0].x() - x0;
}

}  // namespace

TEST(Incline, DimerStaysBelowFrictionAngleAndSlidesAbove) {
  const double mu = 0.5, phi = std::atan(mu) * 180.0 / M_PI;  // 26.57°
  double a = 0.0;
  EXPECT_LT(std::abs(dimerTravel(phi - 2.0, mu, 0.3, a)), 1e-4);
  EXPECT_LT(std::abs(dimerTravel(phi - 0.5, mu, 0.3, a)), 1e-4);
  for (double th : {phi + 0.5, phi + 5.0}) {
    const double travel = dimerTravel(th, mu, 0.3, a);
    const double r = th * M_PI / 180.0;
    const double expected = kG * (std::sin(r) - mu * std::cos(r));
    EXPECT_GT(travel, 1e-4) << th;
    EXPECT_NEAR(a, expected, 0.02 * expected) << "theta " << th;
  }
}

namespace {
double sphereTravel(double thetaDeg, double muRoll, double t, double& accel) {
  auto s = inclineScene(thetaDeg, 0.5, muRoll);
  s->addSphere(Vec3(0, 0, kR - 1e-6), kR, kRho);
  s->advance(static_cast<long>(0.05 / s->timeStep()));
  const double x0 = s->bodies().position[0].x();
  const double v0 = s->bodies().velocity[0].x();
  const long n = static_cast<long>(t / s->timeStep());
  s->advance(n);
  accel = (s->bodies().velocity[0].x() - v0) / (static_cast<double>(n) * s->timeStep());
  return s->bodies().position[0].x() - x0;
}
}  // namespace

TEST(Incline, SphereWithRollingResistanceStaysIffTanThetaBelowMuRoll) {
  const double muRoll = 0.1, phi = std::atan(muRoll) * 180.0 / M_PI;  // 5.71°
  double a = 0.0;
  EXPECT_LT(std::abs(sphereTravel(phi - 1.0, muRoll, 0.3, a)), 1e-4);
  for (double th : {phi + 1.0, phi + 4.0}) {
    const double travel = sphereTravel(th, muRoll, 0.3, a);
    const double r = th * M_PI / 180.0;
    const double expected = kG * (std::sin(r) - muRoll * std::cos(r)) / 1.4;
    EXPECT_GT(travel, 1e-4) << th;
    EXPECT_NEAR(a, expected, 0.02 * expected) << "theta " << th;
  }
}

TEST(Incline, SphereWithoutRollingResistanceRollsAtAnyAngle) {
  double a = 0.0;
  EXPECT_GT(sphereTravel(2.0, 0.0, 0.3, a), 1e-3);
  const double expected = kG * std::sin(2.0 * M_PI / 180.0) / 1.4;  // rolling without slip
  EXPECT_NEAR(a, expected, 0.02 * expected);
}

TEST(RollingResistance, RollingSphereStopsWithinAnalyticDistance) {
  const double muRoll = 0.1, v0 = 0.2;
  auto s = inclineScene(0.0, 0.5, muRoll);
  const double m = kRho * 4.0 / 3.0 * M_PI * kR * kR * kR;
  const double z = kR - m * kG / 1e5;  // static overlap
  const RigidShape ball = RigidShape::sphere(kR, kRho);
  s->addBody(ball, Vec3(0, 0, z), Quat::Identity(), Vec3(v0, 0, 0), Vec3(0, v0 / z, 0));
  double xmax = 0.0;
  for (int k = 0; k < 200; ++k) {  // 0.8 s; it stops after v0 / a = 0.29 s
    s->advance(200);
    xmax = std::max(xmax, s->bodies().position[0].x());
  }
  const double expected = v0 * v0 / (2.0 * (5.0 / 7.0) * muRoll * kG);  // 0.02855 m
  EXPECT_NEAR(xmax, expected, 0.03 * expected);
  EXPECT_LT(std::abs(s->bodies().velocity[0].x()), 1e-3);
}
