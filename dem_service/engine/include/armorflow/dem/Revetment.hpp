#pragma once
// The revetment builder: armour stones of class CP90/250 from procedural clump templates, rained
// onto a rigid core slope against the left flume wall and settled with the DEM engine.
//
//   RevetmentSettings s = readRevetmentSettings(config);   // RevetmentConfig.hpp
//   Scene scene;
//   RevetmentReport r = buildRevetment(s, scene);          // walls + settled stones
//
// Steps (docs/revetment.md): templates (ClumpTemplates.hpp) → for each stone a shape category by
// the mix, a template, a mass from the truncated lognormal (StoneShapes.hpp), a uniform random
// orientation and a point uniform on the core surface; the stone is lowered onto the core or the
// stones already placed (sequential deposition, balls never overlap) → the scene settles under
// gravity with the engine's linear contact model until every stone is slower than settleSpeed →
// the layer porosity is measured in a control volume inside the layer. Deterministic: the same
// settings (seed) give a bitwise identical revetment for any thread count.
#include <cstddef>
#include <span>
#include <vector>

#include "armorflow/dem/ClumpTemplates.hpp"
#include "armorflow/dem/RevetmentGeometry.hpp"
#include "armorflow/dem/RevetmentSettings.hpp"

namespace armorflow {
class Logger;
}

namespace armorflow::dem {

class Scene;

struct PlannedStone {
  std::size_t templateIndex = 0;        // into RevetmentPlan::templates
  double mass = 0.0;                    // kg
  double nominalDiameter = 0.0;         // m, (m/ρ)^(1/3): the template's scale
  Vec3 position{0, 0, 0};               // m, centre of mass
  Quat orientation = Quat::Identity();  // template (principal) frame → world
};

struct RevetmentPlan {
  std::vector<ClumpTemplate> templates;
  std::vector<PlannedStone> stones;
  double layerVolume = 0.0;      // m³, core area × layer thickness
  double meanStoneVolume = 0.0;  // m³, mean mass / density
  // Balls of stone i in the world frame.
  std::vector<BallSpec> worldBalls(std::size_t stone) const;
};

// Templates, masses, orientations and initial positions; no engine needed.
RevetmentPlan planRevetment(const RevetmentSettings& s, const RevetmentGeometry& g);

struct RevetmentReport {
  std::vector<std::size_t> bodies;  // body indices of the stones in the scene
  std::size_t ballCount = 0;
  double totalMass = 0.0;               // kg
  double meanMass = 0.0, sdMass = 0.0;  // kg, of the placed stones
  double meanNominalDiameter = 0.0;     // m
  bool settled = false;
  double settleTime = 0.0;  // s, simulated
  long settleSteps = 0;
  double settleTimeStep = 0.0;  // s
  double maxSpeed = 0.0;        // m/s, of the stones at the end (incl. |ω| × outer radius)
  double kineticEnergy = 0.0;   // J, at the end
  double wallSeconds = 0.0;     // s, wall-clock time of plan + settle
  bool fromCache = false;       // the settled state came from RevetmentSettings::cacheFile
  // Planned stones (indices into RevetmentPlan::stones, increasing) that came to rest on the flume
  // floor outside the layer and were removed (RevetmentSettings::removeLooseStones), and their
  // mass (kg); the figures above are of the stones kept.
  std::vector<std::size_t> removedStones;
  double removedMass = 0.0;
  // Stones placed in each band of a band build (RevetmentSettings::placementBands > 1), from the
  // bottom up; empty when built at once or read from the cache.
  std::vector<std::size_t> bandStones;
  RevetmentControlVolume controlVolume;  // inner part of the layer
  double layerPorosity = 0.0;            // [-], in controlVolume
  double fullLayerPorosity = 0.0;        // [-], normal distance 0 … layerThickness
  double meanLayerThickness = 0.0;       // m, mean of the highest stone top per Dn50 × Dn50 patch
};

// Adds the walls and the stones to `scene` and settles them. The scene's gravity is used (set it
// before; the default is −9.81 m/s² in z); its contact model, time step and time are restored
// afterwards (the settled state and contact history remain). With removeLooseStones the planned
// stones settle first in a trial scene and those that came to rest outside the layer
// (outsideLayer) are left out of `scene`; the others are placed where the trial had them and
// settle again with the final parameters.
RevetmentReport buildRevetment(const RevetmentSettings& s, Scene& scene);
RevetmentReport buildRevetment(const RevetmentSettings& s, Scene& scene, const Logger& log);

// Whether a stone centred at p lies on the flume floor outside the layer: its centre less than
// dn50 above the core or bottom, and beyond the reach (x < −dn50/2 or x > L + dn50/2) or farther
// across than the layer's foot (RevetmentGeometry::footY: the toe wall, else the outer foot) by
// more than dn50/2. The criterion of the flume report's `loose_stones` (scripts/flume_report.py).
bool outsideLayer(const RevetmentSettings& s, const RevetmentGeometry& geom, const Vec3& p,
                  double dn50);

// The default control volume: the full-section reach less one Dn50 at each end, the slope face
// less one Dn50 at crest and toe, normal distance from 0.1 to 0.7 × layer thickness.
RevetmentControlVolume defaultControlVolume(const RevetmentGeometry& g, double dn50);

// Solid fraction of the balls in a control volume, by counting lattice points (spacing h, m)
// covered by a ball; error ≈ (h / ball radius)² ≪ 1 % at h = 4 mm for these stones.
double solidFraction(std::span<const Vec3> centres, std::span<const double> radii,
                     const RevetmentGeometry& g, const RevetmentControlVolume& cv, double h);

}  // namespace armorflow::dem
