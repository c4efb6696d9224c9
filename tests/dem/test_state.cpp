// State save/restore and determinism, compared bit for bit (memcmp of every body's state):
//  * save after 8000 steps, continue 3000 → A; restore into a fresh model, 2000 steps → B: A == B;
//  * one advance(11000) == advance(8000) + advance(3000) == A (the split of advance() is
//  invisible);
//  * 1 and 2 OpenMP threads give identical states.
// The scene has clumps, spheres, plane and triangle walls, friction and rolling resistance, so the
// contact history (ball–ball and ball–wall) and Verlet rebuilds are exercised.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/DemModel.hpp"

using namespace armorflow::dem;

namespace {

DemSettings smallBed(int threads) {
  DemSettings s;
  s.scenario = "lattice_bed";
  LatticeBedSpec& L = s.latticeBed;
  L.counts = {4, 4, 5};
  L.spacing = Vec3(0.02, 0.02, 0.02);
  L.origin = Vec3(0.01, 0.01, 0.035);
  L.boxHi = Vec3(0.08, 0.08, 1.0);
  L.jitterVelocity = 0.3;
  L.clumpBalls = {BallSpec{Vec3(-0.003, 0, 0), 0.005}, BallSpec{Vec3(0.003, 0, 0), 0.004},
                  BallSpec{Vec3(0, 0.003, 0.002), 0.003}};
  s.rollingResistance = true;
  s.stone.muRoll = 0.1;
  s.wall.muRoll = 0.1;
  s.timeStep = 2e-5;
  s.skin = 0.001;
  s.threads = threads;
  s.clumpResolution = 32;
  // A sloping triangle across the floor.
  s.polygons.push_back(PolygonSpec{{Vec3(0, 0, 0.0), Vec3(0.08, 0, 0.02), Vec3(0, 0.08, 0.0)}});
  s.particles.clear();
  return s;
}

// The dynamic state of every body as raw bytes.
std::string stateBytes(const DemModel& m) {
  const BodyArrays& b = m.scene().bodies();
  std::string out;
  auto add = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  for (std::size_t i = 0; i < b.size(); ++i) {
    add(b.position[i].data(), 24);
    add(b.velocity[i].data(), 24);
    add(b.orientation[i].coeffs().data(), 32);
    add(b.angularMomentum[i].data(), 24);
  }
  return out;
}

}  // namespace

TEST(State, RestoredRunContinuesBitForBit) {
  DemModel a(smallBed(1));
  a.advance(8000);
  ASSERT_GT(a.scene().lastContacts().contacts, 0);
  ASSERT_GT(a.scene().lastContacts().wallContacts, 0);
  std::stringstream saved;
  a.save(saved);
  const double tSaved = a.time();
  a.advance(3000);

  DemModel b(smallBed(1));
  b.restore(saved);
  EXPECT_EQ(b.time(), tSaved);
  b.advance(3000);
  EXPECT_EQ(a.time(), b.time());
  EXPECT_TRUE(stateBytes(a) == stateBytes(b)) << "restored run diverged";
  EXPECT_GT(a.scene().neighbors().buildCount(), 2);

  DemModel c(smallBed(1));
  c.advance(11000);
  EXPECT_TRUE(stateBytes(a) == stateBytes(c)) << "advance(8000)+advance(3000) != advance(11000)";
}

TEST(State, ThreadCountDoesNotChangeResults) {
  DemModel one(smallBed(1)), two(smallBed(2));
  one.advance(8000);
  two.advance(8000);
  ASSERT_GT(one.scene().lastContacts().contacts, 0);
  EXPECT_TRUE(stateBytes(one) == stateBytes(two));
}

TEST(State, RefusesStateOfAnotherScene) {
  DemModel a(smallBed(1));
  std::stringstream saved;
  a.save(saved);
  DemSettings other = smallBed(1);
  other.latticeBed.counts = {3, 3, 3};
  DemModel b(other);
  try {
    b.restore(saved);
    FAIL() << "expected an error";
  } catch (const armorflow::Error& e) {
    EXPECT_EQ(e.code(), armorflow::ExitCode::Io);
    EXPECT_NE(std::string(e.what()).find("body count"), std::string::npos) << e.what();
  }
  std::stringstream garbage("not a state file at all");
  EXPECT_THROW(b.restore(garbage), armorflow::Error);
}
