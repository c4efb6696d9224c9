#pragma once
// What the service reads and writes per body.
#include <array>
#include <cstdint>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

struct BodySnapshot {
  std::uint64_t id = 0;                                   // stable identifier
  Vec3 position{0.0, 0.0, 0.0};                           // m, centre of mass
  Vec3 velocity{0.0, 0.0, 0.0};                           // m/s
  Vec3 angularVelocity{0.0, 0.0, 0.0};                    // rad/s, world frame
  std::array<double, 4> orientation{1.0, 0.0, 0.0, 0.0};  // unit quaternion w, x, y, z (body→world)
  double volume = 0.0;                                    // m³, union of the balls
  double diameter = 0.0;                                  // m, volume-equivalent (6V/π)^(1/3)
  double mass = 0.0;                                      // kg
  double density = 0.0;                                   // kg/m³
};

// A load from the fluid on one body, held constant over the DEM sub-steps.
struct ExternalLoad {
  std::uint64_t id = 0;
  Vec3 force{0.0, 0.0, 0.0};   // N
  Vec3 torque{0.0, 0.0, 0.0};  // N·m about the centre of mass, world frame
};

}  // namespace armorflow::dem
