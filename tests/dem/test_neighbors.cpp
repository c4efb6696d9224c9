// Neighbour search: the Verlet lists (rebuilt at skin/2 displacement) never miss a contact
// (touching pairs found by brute force == pairs the model saw, exact), balls of one clump never
// touch each other, and contact history survives rebuilds (a sphere stuck on an incline by
// friction does not creep while the lists are rebuilt over and over: < 1e-6 m), and a scene
// without bodies advances.
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/Scene.hpp"

using namespace armorflow::dem;

TEST(Neighbors, NoContactIsMissedAcrossRebuilds) {
  Scene s;
  s.setGravity(Vec3::Zero());
  const ContactParams p{1e4, 1e4, 0.3, 0.1, 0.1, 0.0};
  s.setContactModel(makeContactModel("linear", p, p, false));
  s.setTimeStep(2e-5);
  s.setSkin(0.0005);
  s.setThreads(2);
  int n = 0;
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i, ++n) {
        const double r = 0.003 + 0.002 * std::abs(std::sin(7.0 * n));  // polydisperse
        const Vec3 v(std::sin(1.3 * n), std::cos(2.1 * n), std::sin(0.7 * n + 1.0));
        s.addSphere(Vec3(0.0105 * i, 0.0105 * j, 0.0105 * k), r, 2500.0, 0.5 * v);
      }
  for (int round = 0; round < 20; ++round) {
    s.advance(100);
    long touching = 0;
    const auto& b = s.balls();
    for (std::size_t i = 0; i < b.size(); ++i)
      for (std::size_t j = i + 1; j < b.size(); ++j)
        if ((b.position[i] - b.position[j]).norm() < b.radius[i] + b.radius[j]) ++touching;
    EXPECT_EQ(touching, s.lastContacts().contacts) << "round " << round;
  }
  EXPECT_GT(s.neighbors().buildCount(), 10);
}

TEST(Neighbors, AnEmptySceneAdvances) {
  // A scene without bodies (a CFD-only run through the DEM service): the neighbour lists of no
  // balls are empty, not a cell grid over infinite bounds (std::length_error before).
  Scene s;
  s.setTimeStep(1e-3);
  s.addPlane(Vec3::Zero(), Vec3(0, 0, 1));
  s.advance(10);
  EXPECT_EQ(s.lastContacts().contacts, 0);
  EXPECT_NEAR(s.time(), 0.01, 1e-15);
}

TEST(Neighbors, BallsOfOneClumpDoNotInteract) {
  Scene s;
  s.setGravity(Vec3::Zero());
  s.setTimeStep(1e-5);
  s.addBody(RigidShape::clump({{Vec3(0, 0, 0), 0.01}, {Vec3(0.01, 0, 0), 0.01}}, 2500.0, 32),
            Vec3::Zero());
  s.advance(100);
  EXPECT_EQ(s.lastContacts().contacts, 0);
  EXPECT_EQ(s.bodies().velocity[0], Vec3::Zero());
  EXPECT_EQ(s.bodies().angularMomentum[0], Vec3::Zero());
}

TEST(Neighbors, ContactHistorySurvivesRebuilds) {
  Scene s;
  const double th = 0.3;  // tan = 0.31 < μ = 0.5: sticks
  s.setGravity(Vec3(9.81 * std::sin(th), 0, -9.81 * std::cos(th)));
  const ContactParams p{1e5, 1e5, 0.5, 0.5, 0.5, 0.0};
  s.setContactModel(makeContactModel("linear", p, p, false));
  s.setTimeStep(2e-5);
  s.setSkin(1e-4);
  s.addPlane(Vec3::Zero(), Vec3(0, 0, 1));
  // A clump cannot roll: it holds by friction alone.
  s.addBody(RigidShape::clump({{Vec3(-0.008, 0, 0), 0.01}, {Vec3(0.008, 0, 0), 0.01}}, 2500.0, 32),
            Vec3(0, 0, 0.01 - 1e-6));
  s.advance(10000);
  // A far-away free-flying ball forces a rebuild every few steps.
  s.addSphere(Vec3(10, 10, 10), 0.01, 2500.0, Vec3(10.0, 0, 0));
  const double x0 = s.bodies().position[0].x();
  const long b0 = s.neighbors().buildCount();
  s.advance(20000);
  EXPECT_GT(s.neighbors().buildCount() - b0, 1000);
  EXPECT_LT(std::abs(s.bodies().position[0].x() - x0), 1e-6);
}
