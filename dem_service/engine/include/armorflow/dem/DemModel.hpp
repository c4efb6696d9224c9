#pragma once
// The facade the DEM service uses: builds the scene from DemSettings, runs it with external loads
// from the fluid held constant over the sub-steps, exchanges body states by stable id, and saves
// and restores the state bit for bit. The underlying engine is Scene (scene()).
#include <cstddef>
#include <iosfwd>
#include <memory>
#include <vector>

#include "armorflow/dem/BallArrays.hpp"
#include "armorflow/dem/BodySnapshot.hpp"
#include "armorflow/dem/DemSettings.hpp"
#include "armorflow/dem/Scene.hpp"

namespace armorflow::dem {

class DemModel {
 public:
  // Validates the settings (armorflow::Error(Config) naming key and value), builds the scenario
  // and sets the time step (settings.timeStep, or safetyFactor × critical if it is 0).
  explicit DemModel(const DemSettings& settings);
  ~DemModel();

  double criticalTimeStep() const;  // s, safety factor applied
  void setTimeStep(double dt);      // s
  double timeStep() const;
  double time() const;  // s, simulated
  void setTime(double t);
  // nSteps steps; the external loads stay as last set. Throws Error(Numerical) on NaN/Inf or an
  // unstable step, naming body id, quantity and simulated time.
  void advance(long nSteps);

  std::size_t bodyCount() const;
  std::vector<BodySnapshot> bodies() const;  // in body-index order
  // Replaces all external loads: listed bodies get theirs, all others zero. Unknown id or a
  // non-finite load → armorflow::Error.
  void setExternalLoads(const std::vector<ExternalLoad>& loads);

  // Ball arrays for porosity and output: position, radius, body (index into bodies()), velocity.
  const BallArrays& balls() const { return scene_->balls(); }

  void save(std::ostream& out) const;
  void restore(std::istream& in);

  const Scene& scene() const { return *scene_; }
  Scene& scene() { return *scene_; }
  const DemSettings& settings() const { return settings_; }

 private:
  DemSettings settings_;
  std::unique_ptr<Scene> scene_;
};

}  // namespace armorflow::dem
