#pragma once
// Rigid bodies (spheres and clumps) as a struct of arrays, indexed by body. A body's state is its
// centre of mass, velocity, orientation (unit quaternion, body → world) and angular momentum in
// the world frame; the angular velocity is derived (ω = R I⁻¹ Rᵀ L). Bodies are never reordered,
// so an index stays valid; `id` is the stable external identifier.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

struct BodyArrays {
  std::vector<std::uint64_t> id;      // stable identifier (unique)
  std::vector<Vec3> position;         // m, centre of mass, world frame
  std::vector<Vec3> velocity;         // m/s
  std::vector<Quat> orientation;      // body (principal axes) → world, unit
  std::vector<Vec3> angularMomentum;  // kg·m²/s, about the COM, world frame
  std::vector<Vec3> angularVelocity;  // rad/s, world frame (derived from L and orientation)
  std::vector<double> mass;           // kg
  std::vector<double> invMass;        // 1/kg
  std::vector<Vec3> inertia;          // kg·m², principal moments (body frame)
  std::vector<Vec3> invInertia;       // 1/(kg·m²)
  std::vector<double> volume;         // m³, union of the balls
  std::vector<double> density;        // kg/m³
  std::vector<std::uint32_t> firstBall;
  std::vector<std::uint32_t> ballCount;
  std::vector<std::uint8_t> spherical;  // one ball at the COM, isotropic inertia: fast path
  std::vector<Vec3> externalForce;      // N, e.g. fluid force, held constant over sub-steps
  std::vector<Vec3> externalTorque;     // N·m about the COM, world frame

  std::size_t size() const { return id.size(); }
};

}  // namespace armorflow::dem
