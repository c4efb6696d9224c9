// Normal collision of the linear spring–dashpot against the analytic solution (full dashpot,
// contact from first overlap until the overlap returns to zero):
//   e = exp(−β π / sqrt(1 − β²)),  t_c = π / (ω0 sqrt(1 − β²)),  ω0 = sqrt(k_n / m_eff).
// Tolerance 1 % on both (the time step is t_c / 2000, so the discretisation error is ~1e-3).
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/dem/ContactLaws.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/Scene.hpp"

using namespace armorflow::dem;

namespace {

struct Collision {
  double restitution;
  double duration;
};

// Two equal spheres head-on (wall = false) or one sphere onto a plane (wall = true).
Collision collide(double beta, bool wall) {
  const double r = 0.01, rho = 2500.0, kn = 1e4, v0 = 0.1;
  ContactParams p{kn, kn, 0.0, beta, beta, 0.0};
  Scene scene;
  scene.setGravity(Vec3::Zero());
  scene.setContactModel(makeContactModel("linear", p, p, false));
  scene.setSkin(0.001);
  const double m = rho * 4.0 / 3.0 * M_PI * r * r * r;
  const double meff = wall ? m : 0.5 * m;
  const double tc = law::linearContactDuration(beta, kn, meff);
  scene.setTimeStep(tc / 2000.0);
  const double gap = 0.2 * r;
  if (wall) {
    scene.addPlane(Vec3(0, 0, 0), Vec3(0, 0, 1));
    scene.addSphere(Vec3(0, 0, r + gap), r, rho, Vec3(0, 0, -v0));
  } else {
    scene.addSphere(Vec3(-r - 0.5 * gap, 0, 0), r, rho, Vec3(0.5 * v0, 0, 0));
    scene.addSphere(Vec3(r + 0.5 * gap, 0, 0), r, rho, Vec3(-0.5 * v0, 0, 0));
  }
  auto overlap = [&] {
    const auto& x = scene.bodies().position;
    return wall ? r - x[0].z() : 2 * r - (x[1] - x[0]).norm();
  };
  double tStart = -1.0, tEnd = -1.0;
  for (int s = 0; s < 100000 && tEnd < 0; ++s) {
    scene.advance(1);
    const double d = overlap();
    if (tStart < 0 && d > 0) tStart = scene.time();
    if (tStart >= 0 && d <= 0) tEnd = scene.time();
  }
  const auto& v = scene.bodies().velocity;
  const double vAfter = wall ? v[0].z() : v[1].x() - v[0].x();
  // Overlap is sampled once per step: first/last contact each known within one step, half a
  // step on average; the midpoint estimate is (tEnd − tStart).
  return {vAfter / v0, tEnd - tStart};
}

}  // namespace

class CollisionTest : public ::testing::TestWithParam<std::tuple<double, bool>> {};

TEST_P(CollisionTest, RestitutionAndDurationMatchAnalytic) {
  const auto [beta, wall] = GetParam();
  const Collision c = collide(beta, wall);
  const double r = 0.01, m = 2500.0 * 4.0 / 3.0 * M_PI * r * r * r;
  const double e = law::linearRestitution(beta);
  const double tc = law::linearContactDuration(beta, 1e4, wall ? m : 0.5 * m);
  EXPECT_NEAR(c.restitution, e, 0.01 * e) << "beta " << beta;
  EXPECT_NEAR(c.duration, tc, 0.01 * tc) << "beta " << beta;
}

INSTANTIATE_TEST_SUITE_P(Betas, CollisionTest,
                         ::testing::Combine(::testing::Values(0.0, 0.1, 0.4, 0.7),
                                            ::testing::Bool()));
