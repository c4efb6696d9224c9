#pragma once
// The random numbers of the revetment builder, reproducible bit for bit on every platform for a
// given seed: std::mt19937_64 (its sequence is fixed by the C++ standard) with our own uniform,
// normal (Box–Muller) and rotation draws (the standard distributions are implementation-defined).
#include <cstdint>
#include <random>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

class RevetmentRandom {
 public:
  explicit RevetmentRandom(std::uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal (Box–Muller; one value per call, the pair's second is discarded so the
  // stream position does not depend on call history).
  double normal();
  // Uniformly distributed rotation (Shoemake 1992, "Uniform random rotations", Graphics Gems III).
  Quat rotation();
  // Uniform direction on the unit sphere.
  Vec3 direction();
  // An independent stream for a sub-task (e.g. one clump template), derived from this one.
  std::uint64_t split() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

}  // namespace armorflow::dem
