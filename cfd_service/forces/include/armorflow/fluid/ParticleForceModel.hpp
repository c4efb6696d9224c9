#pragma once
// The fluid force on each particle: gathers the fluid quantities at the particle (with the
// configured interpolation), calls the plain force laws and keeps the per-particle state that the
// history, added-mass and turbulent-dispersion contributions need. Used by the CFD service (live
// flow) and by the DEM service (imposed flow); it does not depend on the CFD solver.
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <unordered_map>
#include <vector>

#include "armorflow/common/Log.hpp"
#include "armorflow/fluid/DragLawRegistry.hpp"
#include "armorflow/fluid/FlowField.hpp"
#include "armorflow/fluid/ForceSettings.hpp"
#include "armorflow/fluid/ParticleForce.hpp"
#include "armorflow/fluid/ParticleMemory.hpp"
#include "armorflow/fluid/ParticleState.hpp"

namespace armorflow::fluid {

// Counts from the last compute() call.
struct ForceModelStats {
  std::size_t particles = 0;
  std::size_t outsideGrid = 0;      // particles outside the grid (force set to zero)
  std::size_t porosityClamped = 0;  // particles whose porosity was raised to minPorosity
  std::size_t stateResets = 0;      // particles whose history was restarted (time went back)
  double minPorositySeen = 1.0;     // before clamping
};

class ParticleForceModel {
 public:
  // Validates the settings (armorflow::Error(Config) naming the field) and resolves the drag law.
  explicit ParticleForceModel(ForceSettings settings);

  // Forces at `time` (s) for the particles in `particles`; `out` is resized and filled in the
  // same order. `dt` (s, > 0) is the caller's step; times within 1e-6 dt of the latest evaluated
  // time count as a repeat of it (the per-particle state is then recomputed, not advanced).
  // Per-particle state of particles absent from the call is dropped. Particles outside the grid
  // get a zero force (outsideGrid = true, counted, one warning per call) and lose their state.
  // NaN/Inf in inputs or results throws armorflow::Error(Numerical) naming particle, quantity
  // and time; so does a porosity outside [0, 1].
  void compute(const FlowField& flow, const std::vector<ParticleState>& particles, double time,
               double dt, std::vector<ParticleForce>& out);

  // Per-particle state, bit for bit (binary, host byte order); restore replaces the current
  // state and throws armorflow::Error(Io) on a malformed stream.
  void save(std::ostream& os) const;
  void restore(std::istream& is);

  const ForceSettings& settings() const { return settings_; }
  const ForceModelStats& lastStats() const { return stats_; }
  std::size_t trackedParticles() const { return memory_.size(); }
  const Logger& logger() const { return log_; }

 private:
  ForceSettings settings_;
  DragCoefficientFn dragLaw_;
  std::unordered_map<std::uint64_t, ParticleMemory> memory_;
  std::uint64_t stamp_ = 0;
  ForceModelStats stats_;
  Logger log_{"fluid.forces"};
};

}  // namespace armorflow::fluid
