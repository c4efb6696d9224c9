#pragma once
// Settings of the revetment builder (config keys "revetment.*", see RevetmentConfig.hpp and
// docs/revetment.md). SI units.
//
// Frame: x along the flume (flow direction), y across from the left flume wall (y = 0), z up from
// the flume bottom (z = 0). The rigid core's cross-section is a berm at the crest height from the
// wall to the crest, then the slope of V:H = 1:slope down to the toe on the bottom. Optional
// ramps at both ends scale the cross-section linearly about the wall–bottom corner from 0 (at the
// reach ends) to 1, so the flow cross-section narrows and widens as in the flume.
#include <array>
#include <cstdint>

#include "armorflow/dem/ContactParams.hpp"
#include "armorflow/dem/StoneShapes.hpp"

namespace armorflow::dem {

// Where the toe wall stands across the flume (RevetmentGeometry::footY).
enum class ToeWallPosition {
  Foot,     // where the layer's outer surface meets the bottom: y = toe_y + t / sin α (the layer
            // thins out on the floor in a wedge of t / sin α: 0.31 m on 1:1, 0.69 m on 1:3)
  EndFace,  // where the layer ends in a face normal to the slope through the core toe:
            // y = toe_y + t sin α (no wedge on the floor; the wall then holds the layer's end face)
};

struct RevetmentSettings {
  // ---- geometry (m) ----
  double length = 1.0;          // reach length L along x
  double width = 1.47;          // flume width (right wall at y = width)
  double slope = 1.0;           // H per V: 1 for a 1:1 slope, 3 for 1:3
  double crestHeight = 0.40;    // z of the core crest
  double toeY = 0.60;           // y of the core toe (crest at toeY − slope · crestHeight ≥ 0)
  double rampUpstream = 0.0;    // length of the upstream ramp (0: none)
  double rampDownstream = 0.0;  // length of the downstream ramp (0: none)
  bool endWalls = true;         // planes at x = 0 and x = L holding the stones
  // Toe wall: a vertical strip along the foot of the layer (at toeWallPosition), this high; 0: none
  // (stones then roll onto the bottom).
  double toeWallHeight = 0.218;
  ToeWallPosition toeWallPosition = ToeWallPosition::Foot;
  double layerThickness = 0.218;  // armour layer thickness normal to the slope (2 Dn50)
  // ---- stones ----
  StoneGrading grading;       // CP90/250
  double density = 2650.0;    // kg/m³
  int ballsPerClump = 10;     // clump resolution (low ≈ 4–10, high ≈ 20–30)
  int templatesPerShape = 3;  // templates generated per shape category
  std::array<double, 3> shapeMix{1.0 / 3, 1.0 / 3, 1.0 / 3};  // platy, elongated, compact
  double targetPorosity = 0.45;  // used to size the number of stones from the layer volume
  int stoneCount = 0;            // 0: from layer volume × (1 − targetPorosity) / mean volume
  std::uint64_t seed = 1;
  // Placement: each stone is lowered onto the core or the stones placed before at a point uniform
  // on the core surface; of this many candidate points, the one where it comes to lie lowest
  // above the core is taken (a builder filling the lowest gap first: an even layer). 1: the first
  // point, stones rained at random (they pile up where they happen to fall).
  int placementCandidates = 1;
  // Build in this many bands from the bottom up (1: all stones placed, then settled at once). The
  // planned stones are split by the height of their planned centres into bands of equal number;
  // each band is lowered at its planned spots and orientations onto the bands below as they
  // settled, and the stones so far settle before the next band is placed: a builder laying the
  // layer up the slope, each stone seated on those below it.
  int placementBands = 1;
  // ---- settling (contact model "linear" of the core) ----
  // The final contact parameters (the paper's: kn = ks = 1e8 N/m, μ = 5.5, βn = βs = 0.4). The
  // stones first settle with the stiffnesses × settleSoftening (larger time step), then the
  // stiffness is raised geometrically in settleRampStages stages of settleRampTime each (so the
  // overlaps relax quasi-statically instead of popping), then the scene runs with the final
  // parameters until it is quiet again.
  ContactParams settleContact{1.0e8, 1.0e8, 5.5, 0.4, 0.4, 0.0};      // stone–stone
  ContactParams settleWallContact{1.0e8, 1.0e8, 5.5, 0.4, 0.4, 0.0};  // stone–wall
  // PFC rrlinear rolling resistance while settling (with the μ_r of the contacts above), so that
  // a run with rolling resistance starts from a layer that settled with it.
  bool settleRollingResistance = false;
  double settleSoftening = 0.01;  // [-], stiffness factor of the first phase
  int settleRampStages = 8;
  double settleRampTime = 0.02;       // s, simulated per stage
  double settleTimeStepFactor = 0.2;  // Δt = factor × critical time step
  double settleMaxTime = 4.0;         // s, simulated, per quiet phase
  double settleSpeed = 0.005;         // m/s: quiet when every stone is slower (5 checks in a row)
  // Cundall's local damping α while settling (Integrator.hpp; PFC's default 0.7 for quasi-static
  // settling): the soft, ramp and final phases run damped, then a last phase without damping
  // checks that the layer stays quiet. 0: no damping.
  double settleLocalDamping = 0.7;
  int threads = 1;  // OpenMP threads while settling
  // Remove the stones that come to rest on the flume floor outside the layer (Revetment.hpp,
  // outsideLayer): a builder in the flume would not leave them there.
  bool removeLooseStones = true;
  // With removeLooseStones: put the loose stones back into the settled layer's lowest gaps
  // (placed as at the start, each at the spot of placementCandidates nearest the core) for up to
  // four settling rounds before removing those still outside, so that the layer keeps its stones:
  // a builder picks up what rolled off and lays it where the layer is thin.
  bool replaceLooseStones = false;
  // Settled state cache: when the file exists and matches the planned stones, the settling is
  // skipped and the scene restored from it (bit for bit the state a build leaves); otherwise the
  // build settles and writes it (temporary file, then rename). Empty: no cache.
  std::string cacheFile;
};

}  // namespace armorflow::dem
