// The plain force laws of ContactLaws.hpp against hand-computed values (exact to rounding, 1e-12).
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/dem/ContactLaws.hpp"

using namespace armorflow::dem;

TEST(ContactLaws, DashpotCoefficientIsTwoBetaSqrtMk) {
  EXPECT_NEAR(law::dashpotCoefficient(0.4, 6.544985e-4, 1.0e4), 2 * 0.4 * std::sqrt(6.544985),
              1e-12);
}

TEST(ContactLaws, Bed32kGammaMatchesLiggghts) {
  // bed32k.liggghts: γ = 2 β sqrt(k / m_eff) = 3127.056 1/s, i.e. c = m_eff γ (to 1e-6).
  const double m = 2500.0 * 4.0 / 3.0 * M_PI * std::pow(0.005, 3);
  const double meff = law::effectiveMass(m, m);
  EXPECT_NEAR(law::dashpotCoefficient(0.4, meff, 1e4) / meff, 3127.056, 1e-3);
  EXPECT_DOUBLE_EQ(law::effectiveMass(m, INFINITY), m);
}

TEST(ContactLaws, ShearStickAddsDashpotSlipDoesNot) {
  const Vec3 vs(0.1, 0, 0);
  // Stick: trial = 0 − ks vs dt = (−1e-3·1e4·0.1) = −1 N, below μ F = 5 N.
  auto s = law::linearShearForce(Vec3::Zero(), vs, 1e-3, 1e4, 2.0, 0.5, 10.0);
  EXPECT_FALSE(s.sliding);
  EXPECT_NEAR(s.spring.x(), -1.0, 1e-12);
  EXPECT_NEAR(s.total.x(), -1.0 - 0.2, 1e-12);
  // Slip: trial −1 N above μ F = 0.5 N → limited to 0.5 N, no dashpot.
  s = law::linearShearForce(Vec3::Zero(), vs, 1e-3, 1e4, 2.0, 0.5, 1.0);
  EXPECT_TRUE(s.sliding);
  EXPECT_NEAR(s.spring.x(), -0.5, 1e-12);
  EXPECT_NEAR(s.total.x(), -0.5, 1e-12);
}

TEST(ContactLaws, HistoryRotatesIntoContactPlaneKeepingLength) {
  const Vec3 h(1.0, 0.0, 0.2);
  const Vec3 n = Vec3(0.1, 0.0, 1.0).normalized();
  const Vec3 r = law::rotateIntoPlane(h, n);
  EXPECT_NEAR(r.dot(n), 0.0, 1e-14);
  EXPECT_NEAR(r.norm(), h.norm(), 1e-14);
}

TEST(ContactLaws, RollingMomentLimitedByMuRollRFn) {
  const double kr = law::rollingStiffness(1e4, 0.005);  // 0.25 N·m/rad
  EXPECT_NEAR(kr, 0.25, 1e-15);
  const Vec3 m = law::rollingResistanceMoment(Vec3::Zero(), Vec3(0, 10.0, 0), 1e-3, kr, 1e-3);
  EXPECT_NEAR(m.y(), -1e-3, 1e-15);  // trial −2.5e-3 limited to 1e-3
}

TEST(ContactLaws, RestitutionOfLinearSpringDashpot) {
  EXPECT_DOUBLE_EQ(law::linearRestitution(0.0), 1.0);
  EXPECT_NEAR(law::linearRestitution(0.4), std::exp(-0.4 * M_PI / std::sqrt(0.84)), 1e-15);
}
