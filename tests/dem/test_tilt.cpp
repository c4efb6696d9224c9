// The tilt test (TiltTest.hpp) against the analytic thresholds of one rigid body on a plane: a
// cube of eight balls (radius r at (±r, ±r, ±r)) resting on z = 0 with gravity turned about y.
// Its four lower balls touch the plane below their centres, so the support's half base is b = r
// and the centre of mass is h = 2r above the plane: it tips when tan θ > b / h = 0.5 (26.565°)
// unless it slides first, when tan θ > μ (16.699° for μ = 0.3). With increments of 0.25° the first
// angle at which the cube has moved (> 0.1 mm, 150 × the shear springs' creep) must be the first
// multiple of 0.25° above the threshold: 16.75° and 26.75°, i.e. the threshold to within 0.25°.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/Scene.hpp"
#include "armorflow/dem/TiltTest.hpp"

using namespace armorflow::dem;

namespace {

constexpr double kG = 9.81, kR = 0.01, kRho = 2500.0;

std::unique_ptr<Scene> cubeOnPlane(double mu) {
  auto s = std::make_unique<Scene>();
  s->setGravity(Vec3(0.0, 0.0, -kG));
  const ContactParams p{1e5, 1e5, mu, 0.3, 0.3, 0.0};
  s->setContactModel(makeContactModel("linear", p, p, false));
  s->setSkin(0.002);
  s->setTimeStep(1e-4);  // 0.22 of the critical step
  s->addPlane(Vec3::Zero(), Vec3(0, 0, 1));
  std::vector<BallSpec> balls;
  for (double x : {-kR, kR})
    for (double y : {-kR, kR})
      for (double z : {-kR, kR}) balls.push_back(BallSpec{Vec3(x, y, z), kR});
  s->addBody(RigidShape::clump(balls, kRho), Vec3(0, 0, 2.0 * kR - 1e-6));
  s->advance(static_cast<long>(0.05 / s->timeStep()));  // settle the normal contacts
  return s;
}

// From `start` in steps of 0.25°, stopping at the first angle at which the cube moved > 1 mm
// (tumbling on down a steep plane it would hit it ever harder).
TiltSchedule schedule(double start = 0.0) {
  TiltSchedule t;
  t.axis = Vec3::UnitY();
  t.start = start;
  t.increment = 0.25;
  t.maxTilt = 35.0;
  t.hold = 0.3;
  t.thresholds = {1e-4, 1e-3};
  t.stopFraction = 1.0;
  return t;
}

// The first multiple of the increment above `threshold` (deg).
double firstAbove(double threshold, double increment) {
  return std::floor(threshold / increment + 1.0) * increment;
}

// Before the onset the cube has not moved by more than 0.01 mm (creep ~ 1e-6 m).
void expectStillBefore(const std::vector<TiltRow>& rows, double at) {
  for (const TiltRow& r : rows) {
    if (r.tilt < at) {
      EXPECT_LT(r.maxDisplacement, 1e-5) << "at " << r.tilt << " deg";
    }
  }
}

double onset(double mu, double start, std::vector<TiltRow>& rows) {
  auto s = cubeOnPlane(mu);
  const std::vector<std::size_t> watched{0};
  rows = runTiltTest(*s, watched, schedule(start));
  const TiltRow* r = firstTiltBeyond(rows, 0, 1);
  return r ? r->tilt : -1.0;
}

}  // namespace

TEST(Tilt, CubeSlidesAtTheFrictionAngle) {
  const double mu = 0.3, phi = std::atan(mu) * 180.0 / M_PI;  // 16.699°, below tipping
  std::vector<TiltRow> rows;
  const double at = onset(mu, 14.0, rows);
  EXPECT_DOUBLE_EQ(at, firstAbove(phi, 0.25)) << "friction angle " << phi << " deg";
  expectStillBefore(rows, at);
}

TEST(Tilt, CubeTipsWhenItsCentreOfMassPassesTheSupport) {
  const double mu = 2.0, tip = std::atan(0.5) * 180.0 / M_PI;  // 26.565°, below atan μ = 63.4°
  std::vector<TiltRow> rows;
  const double at = onset(mu, 24.0, rows);
  EXPECT_DOUBLE_EQ(at, firstAbove(tip, 0.25)) << "tipping angle " << tip << " deg";
  expectStillBefore(rows, at);
}

TEST(Tilt, StopsAtTheFirstAngleAtWhichTheFractionHasFailed) {
  auto s = cubeOnPlane(0.3);
  const TiltSchedule t = schedule(10.0);  // one body: stop when it is beyond 1 mm
  const std::vector<std::size_t> watched{0};
  std::size_t reported = 0;
  const auto rows = runTiltTest(*s, watched, t, [&](const TiltRow&) { ++reported; });
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(reported, rows.size());
  EXPECT_EQ(rows.back().beyond[1], 1u);
  for (std::size_t k = 0; k + 1 < rows.size(); ++k) EXPECT_EQ(rows[k].beyond[1], 0u);
  EXPECT_EQ(rows.front().tilt, 10.0);
  EXPECT_LT(rows.back().tilt, 20.0);
  // The scene keeps the last angle's gravity, turned about y: (−g sin θ, 0, −g cos θ).
  const double th = rows.back().tilt * M_PI / 180.0;
  EXPECT_NEAR(s->gravity().x(), -kG * std::sin(th), 1e-12);
  EXPECT_NEAR(s->gravity().z(), -kG * std::cos(th), 1e-12);
}

TEST(Tilt, RefusesAnInconsistentScheduleNamingTheField) {
  auto s = cubeOnPlane(0.3);
  const std::vector<std::size_t> watched{0};
  const auto message = [&](const TiltSchedule& t, const std::vector<std::size_t>& w) {
    try {
      runTiltTest(*s, w, t);
    } catch (const armorflow::Error& e) {
      EXPECT_EQ(e.code(), armorflow::ExitCode::Config);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  TiltSchedule t = schedule();
  t.axis = Vec3(0, 2, 0);
  EXPECT_NE(message(t, watched).find("axis = (0, 2, 0), expected a unit vector"), std::string::npos)
      << message(t, watched);
  t = schedule();
  t.axis = Vec3::UnitZ();  // along gravity
  EXPECT_NE(message(t, watched).find("perpendicular"), std::string::npos);
  t = schedule();
  t.thresholds = {1e-3, 1e-4};
  EXPECT_NE(message(t, watched).find("thresholds[1] = 0.0001, expected > 0 m and increasing"),
            std::string::npos)
      << message(t, watched);
  t = schedule();
  t.maxTilt = 95.0;
  EXPECT_NE(message(t, watched).find("maxTilt = 95"), std::string::npos);
  t = schedule(40.0);
  EXPECT_NE(message(t, watched).find("maxTilt = 35, expected start (40)"), std::string::npos)
      << message(t, watched);
  EXPECT_NE(message(schedule(), {3}).find("watched body index 3, the scene has 1 bodies"),
            std::string::npos);
  EXPECT_EQ(s->stepCount(), static_cast<long>(0.05 / 1e-4));  // refused before any step
}
