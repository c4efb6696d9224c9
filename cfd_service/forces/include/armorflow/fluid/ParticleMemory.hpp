#pragma once
// Per-particle state kept by ParticleForceModel between calls (history force samples, previous
// velocity for the particle acceleration, turbulence process). Two snapshots are kept so that a
// repeated evaluation at the same time (CFD inner iterations, a redone step) recomputes from the
// same previous state instead of advancing it twice.
#include <cstdint>
#include <deque>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fluid {

struct ParticleSnapshot {
  bool valid = false;
  double time = 0.0;                 // s
  Vec3 velocity = Vec3::Zero();      // particle velocity at `time`, m/s
  Vec3 turbulentZ = Vec3::Zero();    // unit-variance OU state; u' = σ z
  std::uint64_t turbulentDraws = 0;  // random draws used so far (counter of the generator)
};

struct HistorySample {
  double time = 0.0;           // s
  Vec3 relVel = Vec3::Zero();  // w = u − v at `time`, m/s
};

struct ParticleMemory {
  ParticleSnapshot previous;  // at the last time before `current.time`
  ParticleSnapshot current;   // at the latest evaluated time
  std::deque<HistorySample> history;
  std::uint64_t seenStamp = 0;  // transient: last compute() call that saw this particle
};

}  // namespace armorflow::fluid
