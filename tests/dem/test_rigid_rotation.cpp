// Free rotation of a torque-free asymmetric clump (NO_SQUISH splitting), over 1e5 steps:
//  * world angular momentum conserved to 1e-12 (relative): exact by construction up to rounding;
//  * kinetic energy conserved to 1e-5 (relative): bounded O((ω Δt)²) error of the symplectic
//    splitting, ω Δt = 2e-3 here;
//  * orientation stays a unit quaternion to 1e-12;
//  * the body-frame angular velocity after 5 s agrees with Euler's equations integrated by RK4
//    with a 100× smaller step, to 1e-4 (relative to |ω|): the rotation is the right one.
// And: a body with a constant external torque gains angular momentum T·t exactly (1e-12).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "armorflow/dem/Rotation.hpp"
#include "armorflow/dem/Scene.hpp"

using namespace armorflow::dem;

namespace {

RigidShape asymmetricClump() {
  return RigidShape::clump(
      {{Vec3(0, 0, 0), 0.05}, {Vec3(0.06, 0, 0), 0.035}, {Vec3(0, 0.045, 0.015), 0.025}}, 2000.0,
      64);
}

Vec3 eulerRhs(const Vec3& w, const Vec3& I) {
  return Vec3((I.y() - I.z()) * w.y() * w.z() / I.x(), (I.z() - I.x()) * w.z() * w.x() / I.y(),
              (I.x() - I.y()) * w.x() * w.y() / I.z());
}

Vec3 rk4Euler(Vec3 w, const Vec3& I, double t, int steps) {
  const double h = t / steps;
  for (int s = 0; s < steps; ++s) {
    const Vec3 k1 = eulerRhs(w, I), k2 = eulerRhs(w + 0.5 * h * k1, I),
               k3 = eulerRhs(w + 0.5 * h * k2, I), k4 = eulerRhs(w + h * k3, I);
    w += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return w;
}

}  // namespace

TEST(RigidRotation, TorqueFreeAsymmetricClumpConservesMomentumAndEnergy) {
  const RigidShape shape = asymmetricClump();
  Scene scene;
  scene.setGravity(Vec3::Zero());
  const double dt = 1e-4;
  scene.setTimeStep(dt);
  // Close to the intermediate axis: the body tumbles (a demanding case).
  const Vec3 w0(0.3, 20.0, 1.0);
  scene.addBody(shape, Vec3::Zero(), Quat::Identity(), Vec3::Zero(), w0);
  const auto& b = scene.bodies();
  const Vec3 I = b.inertia[0];
  auto worldL = [&] {
    const Quat& q = b.orientation[0];
    return Vec3(q * I.cwiseProduct(q.conjugate() * b.angularVelocity[0]));
  };
  auto energy = [&] { return 0.5 * b.angularVelocity[0].dot(worldL()); };
  const Vec3 L0 = worldL();
  const double E0 = energy();
  double maxEnergyError = 0.0, maxMomentumError = 0.0;
  for (int k = 0; k < 100; ++k) {
    scene.advance(1000);
    maxEnergyError = std::max(maxEnergyError, std::abs(energy() - E0) / E0);
    maxMomentumError = std::max(maxMomentumError, (worldL() - L0).norm() / L0.norm());
    EXPECT_NEAR(b.orientation[0].norm(), 1.0, 1e-12);
  }
  EXPECT_EQ(scene.stepCount(), 100000);
  EXPECT_LT(maxMomentumError, 1e-12);
  EXPECT_LT(maxEnergyError, 1e-5);
}

TEST(RigidRotation, FollowsEulersEquationsInTheBodyFrame) {
  const RigidShape shape = asymmetricClump();
  Scene scene;
  scene.setGravity(Vec3::Zero());
  scene.setTimeStep(1e-4);
  const Quat q0 = Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  const Vec3 w0(0.3, 20.0, 1.0);
  scene.addBody(shape, Vec3::Zero(), q0, Vec3::Zero(), w0);
  const auto& b = scene.bodies();
  const Vec3 wBody0 = b.orientation[0].conjugate() * w0;
  scene.advance(50000);  // 5 s
  const Vec3 wBody = b.orientation[0].conjugate() * b.angularVelocity[0];
  const Vec3 ref = rk4Euler(wBody0, b.inertia[0], 5.0, 5000000);
  EXPECT_LT((wBody - ref).norm() / ref.norm(), 1e-4)
      << wBody.transpose() << " vs " << ref.transpose();
}

TEST(RigidRotation, ConstantExternalTorqueGivesLinearMomentumGrowth) {
  Scene scene;
  scene.setGravity(Vec3::Zero());
  scene.setTimeStep(1e-4);
  scene.addBody(asymmetricClump(), Vec3::Zero());
  const Vec3 T(1e-3, -2e-3, 5e-4), F(0.1, 0, 0);
  scene.setExternalLoad(0, F, T);
  const auto& b = scene.bodies();
  const Vec3 x0 = b.position[0];
  scene.advance(10000);  // 1 s
  EXPECT_LT((b.angularMomentum[0] - T).norm(), 1e-12 * T.norm());
  // Velocity Verlet is exact for a constant force: x − x0 = F t² / 2m (1e-9 relative, rounding
  // of 1e4 additions).
  const double x = 0.5 * F.x() / b.mass[0];
  EXPECT_NEAR(b.position[0].x() - x0.x(), x, 1e-9 * x);
}

// The half-angle cos/sin of the NO_SQUISH sub-rotations: Taylor series below |h| = 0.01 (no libm
// call in the usual DEM step), libm above; both branches agree with libm within 2 ulp of 1 (4.4e-16
// absolute) over the whole range, including the switch and negative angles.
TEST(RotationHalfAngle, TaylorBranchAgreesWithLibm) {
  double worst = 0.0;
  for (double h = 1e-12; h < 0.05; h *= 1.01)
    for (double sign : {1.0, -1.0}) {
      double c = 0, s = 0;
      rotation::halfAngleCosSin(sign * h, c, s);
      worst = std::max({worst, std::abs(c - std::cos(sign * h)), std::abs(s - std::sin(sign * h))});
    }
  std::printf("largest difference from libm: %.3g\n", worst);
  EXPECT_LT(worst, 4.5e-16);
}

// Cundall's local damping (Integrator.hpp): a body moving under a constant load feels
// (1 − α)·F along its motion and (1 + α)·F against it. Thrown up at 2 m/s with α = 0.5 under
// gravity it decelerates at 1.5 g (stops at t = 2/(1.5 g)), then falls at 0.5 g; the velocity
// after 0.3 s follows within g·Δt (the one step at the turn); with α = 0 nothing changes (exactly
// −g t + v0 to rounding), and the setting reads back.
TEST(LocalDamping, ScalesTheLoadAlongAndAgainstTheMotion) {
  const double g = 9.81, dt = 1e-4, v0 = 2.0, alpha = 0.5, t = 0.3;
  for (double a : {0.0, alpha}) {
    Scene scene;
    scene.setGravity(Vec3(0, 0, -g));
    scene.setTimeStep(dt);
    scene.setLocalDamping(a);
    EXPECT_EQ(scene.localDamping(), a);
    scene.addBody(asymmetricClump(), Vec3::Zero(), Quat::Identity(), Vec3(0, 0, v0));
    scene.advance(static_cast<long>(std::lround(t / dt)));
    const double vz = scene.bodies().velocity[0].z();
    const double tTurn = v0 / ((1 + a) * g);
    const double expected = t < tTurn ? v0 - (1 + a) * g * t : -(1 - a) * g * (t - tTurn);
    std::printf("alpha %.1f: v_z(%.1f s) = %.6f m/s, expected %.6f m/s\n", a, t, vz, expected);
    EXPECT_NEAR(vz, expected, a == 0.0 ? 1e-12 : g * dt);
  }
}
