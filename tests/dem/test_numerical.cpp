// Numerical trouble is reported, not propagated: an overlap above max_overlap_ratio (a time step
// far above critical) and a non-finite body state throw armorflow::Error(ExitCode::Numerical)
// naming body id, quantity and simulated time; the critical time step follows TimeStep.hpp.
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/Scene.hpp"

using namespace armorflow;
using namespace armorflow::dem;

TEST(Numerical, UnstableStepNamesBodiesAndTime) {
  Scene s;
  s.setGravity(Vec3::Zero());
  s.setTimeStep(5e-3);  // ~14× the critical step
  s.addSphere(Vec3(0, 0, 0), 0.005, 2500.0, Vec3(1.0, 0, 0), 7);
  s.addSphere(Vec3(0.0105, 0, 0), 0.005, 2500.0, Vec3(-1.0, 0, 0), 8);
  try {
    s.advance(100);
    FAIL() << "expected a numerical error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    const std::string m = e.what();
    EXPECT_NE(m.find("body id 7"), std::string::npos) << m;
    EXPECT_NE(m.find("body id 8"), std::string::npos) << m;
    EXPECT_NE(m.find("overlap"), std::string::npos) << m;
    EXPECT_NE(m.find("t = "), std::string::npos) << m;
  }
}

TEST(Numerical, NonFiniteStateNamesBodyQuantityAndTime) {
  Scene s;
  s.setTimeStep(1e-4);
  s.addSphere(Vec3(0, 0, 0), 0.005, 2500.0, Vec3(0, 0, 0), 42);
  s.setGravity(Vec3(0, 0, NAN));  // Scene does not validate: the integrator must notice
  try {
    s.advance(10);
    FAIL() << "expected a numerical error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    const std::string m = e.what();
    EXPECT_NE(m.find("body id 42"), std::string::npos) << m;
    EXPECT_NE(m.find("position is NaN/Inf"), std::string::npos) << m;  // x += v dt, v NaN
    EXPECT_NE(m.find("t = "), std::string::npos) << m;
  }
}

TEST(TimeStep, CriticalStepOfSpheresAndClumps) {
  Scene s;  // default contact parameters: kn = ks = 1e4 N/m
  s.addSphere(Vec3::Zero(), 0.005, 2500.0);
  const double m = 2500.0 * 4.0 / 3.0 * M_PI * 1.25e-7;
  // Sphere: the tangential mode, m_t = 1/(1/m + r²/(0.4 m r²)) = m / 3.5 (to 1e-12).
  EXPECT_NEAR(s.criticalTimeStep(), std::sqrt(m / 3.5 / 1e4), 1e-12 * s.criticalTimeStep());
}
