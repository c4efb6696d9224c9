#pragma once
// What the force model needs to know about one particle (a sphere or a clump represented by its
// volume-equivalent sphere).
#include <cstdint>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fluid {

struct ParticleState {
  std::uint64_t id = 0;                 // stable across steps (keys the per-particle history state)
  Vec3 position = Vec3::Zero();         // m, centre of mass
  Vec3 velocity = Vec3::Zero();         // m/s
  Vec3 angularVelocity = Vec3::Zero();  // rad/s
  double volume = 0.0;    // m³ (exact clump volume; used by pressure/buoyancy/added mass)
  double diameter = 0.0;  // m, volume-equivalent (used by the drag, lift, history laws)
  double density = 0.0;   // kg/m³ (informational; forces do not depend on it)
};

}  // namespace armorflow::fluid
