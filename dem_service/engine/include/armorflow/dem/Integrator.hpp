#pragma once
// Time integration of the rigid bodies: velocity Verlet (kick–drift–kick) for translation and for
// the angular momentum, with the NO_SQUISH free rotation (Rotation.hpp) in the drift. One step:
//   v += F/m Δt/2, L += T Δt/2                        (kick, forces at t)
//   x += v Δt, q ← free rotation by L over Δt          (drift)
//   balls ← body pose; forces at t+Δt with v(t+Δt/2)  (Scene)
//   v += F/m Δt/2, L += T Δt/2                        (kick)
// The closing kick of a step and the opening kick of the next are done in one pass, as two
// separate additions, so the result is bit-identical to separate passes (advance(a)+advance(b)
// equals advance(a+b)). F = Σ ball forces + m g + F_ext; T = Σ (ball torque + arm × ball force)
// + T_ext, about the centre of mass.
#include <cstddef>
#include <optional>

#include "armorflow/dem/BallArrays.hpp"
#include "armorflow/dem/BodyArrays.hpp"

namespace armorflow::dem {

class Integrator {
 public:
  void setGravity(const Vec3& g) { gravity_ = g; }
  const Vec3& gravity() const { return gravity_; }
  void setThreads(int threads) { threads_ = threads; }
  // Local (non-viscous) damping of Cundall (1987; PFC's "local damping"), for quasi-static
  // settling only: each component of a body's force and torque is reduced by α |F_i| against the
  // sign of the velocity / angular velocity component, F_i ← F_i − α |F_i| sgn(v_i). α in [0, 1);
  // 0 (the default) is no damping. Not a physical force: the revetment builder uses it while
  // settling and switches it off afterwards.
  void setLocalDamping(double alpha) { localDamping_ = alpha; }
  double localDamping() const { return localDamping_; }

  // `halfKicks` (1 or 2) kicks by Δt/2 with the current forces, then drifts by Δt and updates
  // the balls. Returns the lowest index of a body whose state became NaN/Inf, if any.
  std::optional<std::size_t> kickDrift(BodyArrays& bodies, BallArrays& balls, double dt,
                                       int halfKicks) const;
  // The closing half kick; refreshes ω and the balls' velocities for output.
  std::optional<std::size_t> kick(BodyArrays& bodies, BallArrays& balls, double dt) const;
  // Places the balls of body b from its pose and velocities (after a body is added or set).
  static void updateBalls(const BodyArrays& bodies, BallArrays& balls, std::size_t b);
  // ω = R I⁻¹ Rᵀ L of body b.
  static Vec3 angularVelocity(const BodyArrays& bodies, std::size_t b);

 private:
  Vec3 gravity_{0.0, 0.0, -9.81};
  int threads_ = 1;
  double localDamping_ = 0.0;
};

}  // namespace armorflow::dem
