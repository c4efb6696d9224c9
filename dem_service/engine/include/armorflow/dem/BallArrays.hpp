#pragma once
// The balls of all bodies as a struct of arrays (one array per attribute, indexed by ball): the
// contact loop streams through positions and radii and gathers partners' data by index, so each
// attribute is contiguous. Kinematic fields are derived from the owning body after every drift
// (Integrator), forces are gathered into the body before every kick. Balls of one body are
// contiguous: [BodyArrays::firstBall[b], firstBall[b] + ballCount[b]).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

struct BallArrays {
  std::vector<Vec3> position;         // m, centre in the world frame
  std::vector<double> radius;         // m
  std::vector<Vec3> velocity;         // m/s, velocity of the centre (v_body + ω × arm)
  std::vector<Vec3> angularVelocity;  // rad/s, world frame (that of the body)
  std::vector<double> mass;           // kg, mass of the owning body (contact damping uses it)
  std::vector<std::uint32_t> body;    // index of the owning body in BodyArrays
  std::vector<Vec3> offset;           // m, centre − body COM in the body (principal) frame
  std::vector<Vec3> arm;              // m, centre − body COM in the world frame
  std::vector<Vec3> force;            // N, total contact force on the ball
  std::vector<Vec3> torque;           // N·m, contact torque about the ball centre

  std::size_t size() const { return radius.size(); }
  void reserve(std::size_t n);
  // Appends a ball (kinematics zero until the next update from its body); returns its index.
  std::size_t append(std::uint32_t bodyIndex, const Vec3& bodyFrameOffset, double r, double m);
};

}  // namespace armorflow::dem
