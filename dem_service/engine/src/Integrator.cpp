#include "armorflow/dem/Integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armorflow/dem/Parallel.hpp"
#include "armorflow/dem/Rotation.hpp"

namespace armorflow::dem {
namespace {

// Total force and torque on body b at the last force evaluation.
inline void bodyLoads(const BodyArrays& bodies, const BallArrays& balls, std::size_t b,
                      const Vec3& gravity, Vec3& f, Vec3& t) {
  const std::uint32_t k0 = bodies.firstBall[b];
  if (bodies.spherical[b]) {
    f = balls.force[k0];
    t = balls.torque[k0];
  } else {
    f.setZero();
    t.setZero();
    for (std::uint32_t k = k0; k < k0 + bodies.ballCount[b]; ++k) {
      f += balls.force[k];
      t += balls.torque[k] + balls.arm[k].cross(balls.force[k]);
    }
  }
  f += bodies.mass[b] * gravity + bodies.externalForce[b];
  t += bodies.externalTorque[b];
}

inline bool finiteState(const BodyArrays& bodies, std::size_t b) {
  return bodies.position[b].allFinite() && bodies.velocity[b].allFinite() &&
         bodies.angularMomentum[b].allFinite();
}

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

}  // namespace

Vec3 Integrator::angularVelocity(const BodyArrays& bodies, std::size_t b) {
  if (bodies.spherical[b]) return bodies.angularMomentum[b] * bodies.invInertia[b].x();
  const Quat& q = bodies.orientation[b];
  return q * bodies.invInertia[b].cwiseProduct(q.conjugate() * bodies.angularMomentum[b]);
}

void Integrator::updateBalls(const BodyArrays& bodies, BallArrays& balls, std::size_t b) {
  const Mat3 rot = bodies.orientation[b].toRotationMatrix();
  const Vec3& x = bodies.position[b];
  const Vec3& v = bodies.velocity[b];
  const Vec3& w = bodies.angularVelocity[b];
  const std::uint32_t k0 = bodies.firstBall[b];
  for (std::uint32_t k = k0; k < k0 + bodies.ballCount[b]; ++k) {
    const Vec3 arm = rot * balls.offset[k];
    balls.arm[k] = arm;
    balls.position[k] = x + arm;
    balls.velocity[k] = v + w.cross(arm);
    balls.angularVelocity[k] = w;
  }
}

namespace {
// F_i ← F_i − α |F_i| sgn(v_i), per component (Cundall's local damping).
inline void dampLocally(Vec3& f, const Vec3& v, double alpha) {
  for (int i = 0; i < 3; ++i)
    if (v[i] != 0.0) f[i] -= alpha * std::abs(f[i]) * (v[i] > 0.0 ? 1.0 : -1.0);
}
}  // namespace

std::optional<std::size_t> Integrator::kickDrift(BodyArrays& bodies, BallArrays& balls, double dt,
                                                 int halfKicks) const {
  const std::size_t n = bodies.size();
  const double h = 0.5 * dt;
  std::size_t bad = kNone;
#pragma omp parallel for num_threads(threads_) if (n >= kMinParallelItems) schedule(static) \
    reduction(min                                                                           \
              : bad)
  for (std::size_t b = 0; b < n; ++b) {
    Vec3 f, t;
    bodyLoads(bodies, balls, b, gravity_, f, t);
    if (localDamping_ > 0.0) {
      dampLocally(f, bodies.velocity[b], localDamping_);
      dampLocally(t, bodies.angularVelocity[b], localDamping_);
    }
    const Vec3 dv = f * (h * bodies.invMass[b]);
    const Vec3 dl = t * h;
    Vec3 v = bodies.velocity[b] + dv;
    Vec3 l = bodies.angularMomentum[b] + dl;
    if (halfKicks == 2) {
      v += dv;
      l += dl;
    }
    const Vec3 x = bodies.position[b] + v * dt;
    bodies.velocity[b] = v;
    bodies.angularMomentum[b] = l;
    bodies.position[b] = x;
    if (bodies.spherical[b]) {
      const Vec3 w = l * bodies.invInertia[b].x();
      bodies.orientation[b] = rotation::rotateByWorldOmega(bodies.orientation[b], w, dt);
      bodies.angularVelocity[b] = w;
      const std::uint32_t k = bodies.firstBall[b];
      balls.position[k] = x;
      balls.velocity[k] = v;
      balls.angularVelocity[k] = w;
    } else {
      Quat q = bodies.orientation[b];
      Vec3 lBody = q.conjugate() * l;
      rotation::noSquish(q, lBody, bodies.invInertia[b], dt);
      bodies.orientation[b] = q;
      bodies.angularVelocity[b] = q * bodies.invInertia[b].cwiseProduct(lBody);
      updateBalls(bodies, balls, b);
    }
    if (!finiteState(bodies, b)) bad = std::min(bad, b);
  }
  return bad == kNone ? std::nullopt : std::optional<std::size_t>(bad);
}

std::optional<std::size_t> Integrator::kick(BodyArrays& bodies, BallArrays& balls,
                                            double dt) const {
  const std::size_t n = bodies.size();
  const double h = 0.5 * dt;
  std::size_t bad = kNone;
#pragma omp parallel for num_threads(threads_) if (n >= kMinParallelItems) schedule(static) \
    reduction(min                                                                           \
              : bad)
  for (std::size_t b = 0; b < n; ++b) {
    Vec3 f, t;
    bodyLoads(bodies, balls, b, gravity_, f, t);
    if (localDamping_ > 0.0) {
      dampLocally(f, bodies.velocity[b], localDamping_);
      dampLocally(t, bodies.angularVelocity[b], localDamping_);
    }
    bodies.velocity[b] += f * (h * bodies.invMass[b]);
    bodies.angularMomentum[b] += t * h;
    bodies.angularVelocity[b] = angularVelocity(bodies, b);
    const Vec3& v = bodies.velocity[b];
    const Vec3& w = bodies.angularVelocity[b];
    const std::uint32_t k0 = bodies.firstBall[b];
    for (std::uint32_t k = k0; k < k0 + bodies.ballCount[b]; ++k) {
      balls.velocity[k] = v + w.cross(balls.arm[k]);
      balls.angularVelocity[k] = w;
    }
    if (!finiteState(bodies, b)) bad = std::min(bad, b);
  }
  return bad == kNone ? std::nullopt : std::optional<std::size_t>(bad);
}

}  // namespace armorflow::dem
