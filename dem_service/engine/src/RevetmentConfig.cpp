#include "armorflow/dem/RevetmentConfig.hpp"

#include <cstdlib>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/FileBytes.hpp"
#include "armorflow/common/Hash.hpp"
#include "armorflow/dem/DemSettings.hpp"
#include "armorflow/dem/Revetment.hpp"
#include "armorflow/dem/RevetmentGeometry.hpp"
#include "armorflow/dem/ScenarioRegistry.hpp"
#include "armorflow/dem/Scene.hpp"

namespace armorflow::dem {

void declareRevetmentConfig(config::Schema& s) {
  const RevetmentSettings d;
  s.number("length", d.length, 0.05, 200.0, "m", "reach length along x (flow direction)");
  s.number("width", d.width, 0.1, 20.0, "m", "flume width; right wall at y = width");
  s.number("slope", d.slope, 0.5, 6.0, "-", "slope H per V: 1 for 1:1, 3 for 1:3");
  s.number("crest_height", d.crestHeight, 0.01, 10.0, "m",
           "height of the core crest above the bottom");
  s.number("toe_y", d.toeY, 0.01, 20.0, "m",
           "distance of the core toe from the left wall (crest at toe_y − slope × crest_height)");
  s.number("ramp_upstream", d.rampUpstream, 0.0, 100.0, "m",
           "length over which the cross-section grows from 0 at x = 0 (0: no ramp)");
  s.number("ramp_downstream", d.rampDownstream, 0.0, 100.0, "m",
           "length over which the cross-section shrinks to 0 at x = length (0: no ramp)");
  s.boolean("end_walls", d.endWalls, "plane walls at x = 0 and x = length holding the stones");
  s.boolean("cache", true,
            "reuse a settled layer built before with the same dem section by the same dem_service "
            "binary ($ARMORFLOW_CACHE_DIR, else ~/.cache/armorflow; docs/revetment.md)");
  s.number("toe_wall_height", d.toeWallHeight, 0.0, 5.0, "m",
           "height of the vertical toe wall along the foot of the layer (0: none)");
  s.choice("toe_wall_position", std::string("foot"), {"foot", "end_face"},
           "where the toe wall stands: foot = where the layer's outer surface meets the bottom "
           "(toe_y + t / sin α; the layer thins out in a wedge on the floor), end_face = where a "
           "face normal to the slope through the core toe meets the bottom (toe_y + t sin α; no "
           "wedge; a wall as high as the layer there, t cos α, holds its end)");
  s.boolean("remove_loose_stones", d.removeLooseStones,
            "remove the stones that come to rest on the flume floor outside the layer (beyond its "
            "foot or the reach) during the build (docs/revetment.md)");
  s.boolean("replace_loose_stones", d.replaceLooseStones,
            "with remove_loose_stones: put the loose stones back into the settled layer's lowest "
            "gaps (at the spot of placement_candidates nearest the core) for up to four settling "
            "rounds before removing those still outside, so the layer keeps its stones");
  s.number("layer_thickness", d.layerThickness, 0.01, 5.0, "m",
           "armour layer thickness normal to the slope (2 Dn50 = 0.218 m)");
  s.number("density", d.density, 1500.0, 3500.0, "kg/m3", "stone density (flume: 2300–2650)");
  s.number("grading.mean_mass", d.grading.meanMass, 1e-3, 1e5, "kg",
           "mean stone mass of the grading (CP90/250: 2.69)");
  s.number("grading.sd_mass", d.grading.sdMass, 1e-4, 1e5, "kg",
           "standard deviation of the stone mass (CP90/250: 1.93)");
  s.number("grading.sieve_min", d.grading.sieveMin, 1e-3, 5.0, "m",
           "lower class limit (sieve size)");
  s.number("grading.sieve_max", d.grading.sieveMax, 1e-3, 5.0, "m",
           "upper class limit (sieve size)");
  s.number("grading.nominal_per_sieve", d.grading.nominalPerSieve, 0.5, 1.0, "-",
           "nominal diameter per sieve size, Dn = k D (Rock Manual: 0.84)");
  s.integer("balls_per_clump", d.ballsPerClump, 1, 100,
            "balls per clump template (low resolution 4–10, high 20–30)");
  s.integer("templates_per_shape", d.templatesPerShape, 1, 50,
            "clump templates generated per shape category");
  s.numberList("shape_mix", std::vector<double>{d.shapeMix[0], d.shapeMix[1], d.shapeMix[2]}, 0.0,
               1.0, 3, 3, "-", "fractions of platy, elongated and compact stones (normalised)");
  s.number("target_porosity", d.targetPorosity, 0.2, 0.8, "-",
           "porosity used to size the number of stones (flume: n = 0.45)");
  s.integer("placement_candidates", d.placementCandidates, 1, 1000,
            "candidate spots per stone; the stone goes where it lies lowest above the core (1: "
            "rained at random; more: an even layer filled from the lowest gap, docs/revetment.md)");
  s.integer("placement_bands", d.placementBands, 1, 50,
            "build the layer in this many bands of equal stone count from the bottom up, each "
            "lowered onto the bands below and settled before the next (1: all placed, then "
            "settled at once; docs/revetment.md)");
  s.integer("stone_count", d.stoneCount, 0, 10000000,
            "number of stones; 0: layer volume × (1 − target_porosity) / mean stone volume");
  s.integer("seed", static_cast<long>(d.seed), 0, 4611686018427387903L,
            "random seed; the same seed gives the same revetment, bit for bit");
  s.number("settle.softening", d.settleSoftening, 1e-6, 1.0, "-",
           "stiffness factor of the first settling phase (then ramped up to dem.contact.*)");
  s.integer("settle.ramp_stages", d.settleRampStages, 1, 100, "stages of the stiffness ramp");
  s.number("settle.ramp_time", d.settleRampTime, 1e-4, 10.0, "s", "simulated time per ramp stage");
  s.number("settle.time_step_factor", d.settleTimeStepFactor, 0.01, 0.5, "-",
           "settling time step / critical time step");
  s.number("settle.max_time", d.settleMaxTime, 0.01, 100.0, "s",
           "longest simulated time of each settling phase");
  s.number("settle.speed", d.settleSpeed, 1e-6, 1.0, "m/s",
           "settled when every stone (|v| + |ω| r_outer) is slower, 5 checks 0.01 s apart");
  s.number("settle.local_damping", d.settleLocalDamping, 0.0, 0.99, "-",
           "Cundall's local damping while settling (then off, and the layer checked quiet "
           "without it); 0 = none");
  s.boolean("settle.rolling_resistance", true,
            "settle with the run's rolling resistance (dem.contact.rolling_resistance); false: "
            "settle without it and switch it on for the run (stones seated first)");
}

RevetmentSettings readRevetmentSettings(const config::Config& c) {
  RevetmentSettings s;
  const std::string p = "revetment.";
  s.length = c.number(p + "length");
  s.width = c.number(p + "width");
  s.slope = c.number(p + "slope");
  s.crestHeight = c.number(p + "crest_height");
  s.toeY = c.number(p + "toe_y");
  s.rampUpstream = c.number(p + "ramp_upstream");
  s.rampDownstream = c.number(p + "ramp_downstream");
  s.endWalls = c.boolean(p + "end_walls");
  s.toeWallHeight = c.number(p + "toe_wall_height");
  s.toeWallPosition = c.string(p + "toe_wall_position") == "end_face" ? ToeWallPosition::EndFace
                                                                      : ToeWallPosition::Foot;
  s.removeLooseStones = c.boolean(p + "remove_loose_stones");
  s.replaceLooseStones = c.boolean(p + "replace_loose_stones");
  if (s.replaceLooseStones && !s.removeLooseStones)
    throw configError(c.where(p + "replace_loose_stones") + ": " + p +
                      "replace_loose_stones = true needs " + p +
                      "remove_loose_stones = true (the stones put back are those the build would "
                      "remove), got false; expected replace_loose_stones: false or "
                      "remove_loose_stones: true");
  s.layerThickness = c.number(p + "layer_thickness");
  s.density = c.number(p + "density");
  s.grading.meanMass = c.number(p + "grading.mean_mass");
  s.grading.sdMass = c.number(p + "grading.sd_mass");
  s.grading.sieveMin = c.number(p + "grading.sieve_min");
  s.grading.sieveMax = c.number(p + "grading.sieve_max");
  s.grading.nominalPerSieve = c.number(p + "grading.nominal_per_sieve");
  s.ballsPerClump = static_cast<int>(c.integer(p + "balls_per_clump"));
  s.templatesPerShape = static_cast<int>(c.integer(p + "templates_per_shape"));
  const auto mix = c.numberList(p + "shape_mix");
  for (std::size_t i = 0; i < 3; ++i) s.shapeMix[i] = mix.at(i);
  s.targetPorosity = c.number(p + "target_porosity");
  s.stoneCount = static_cast<int>(c.integer(p + "stone_count"));
  s.placementCandidates = static_cast<int>(c.integer(p + "placement_candidates"));
  s.placementBands = static_cast<int>(c.integer(p + "placement_bands"));
  s.seed = static_cast<std::uint64_t>(c.integer(p + "seed"));
  s.settleSoftening = c.number(p + "settle.softening");
  s.settleRampStages = static_cast<int>(c.integer(p + "settle.ramp_stages"));
  s.settleRampTime = c.number(p + "settle.ramp_time");
  s.settleTimeStepFactor = c.number(p + "settle.time_step_factor");
  s.settleMaxTime = c.number(p + "settle.max_time");
  s.settleSpeed = c.number(p + "settle.speed");
  s.settleLocalDamping = c.number(p + "settle.local_damping");
  // Cross-checks of the geometry (toe behind the wall, ramps longer than the reach, ...), with
  // the file:line of the slope key.
  try {
    const RevetmentGeometry check(s);
  } catch (const Error& e) {
    throw configError(c.where(p + "toe_y") + ": " + e.what());
  }
  return s;
}

std::optional<std::uint64_t> fileFingerprint(const std::string& path) {
  try {
    return fnv1a64(readWholeFile(path));
  } catch (const Error&) {
    return std::nullopt;
  }
}

std::string revetmentCacheFile(const std::string& sectionYaml, const Vec3& gravity,
                               const std::string& executable) {
  std::string dir;
  if (const char* e = std::getenv("ARMORFLOW_CACHE_DIR"); e && *e)
    dir = e;
  else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
    dir = std::string(x) + "/armorflow";
  else if (const char* h = std::getenv("HOME"); h && *h)
    dir = std::string(h) + "/.cache/armorflow";
  else
    return "";
  // The binary by its contents (2 MB: a few ms), not its path or time stamp: a copied binary
  // folder reuses the layers its original settled.
  const auto exe = fileFingerprint(executable);
  if (!exe) return "";  // no way to tell this binary from another: no cache
  std::ostringstream key;
  key.precision(17);
  key << sectionYaml << "\ngravity " << gravity.x() << ' ' << gravity.y() << ' ' << gravity.z()
      << "\nexe " << std::hex << *exe;
  std::ostringstream name;
  name << dir << "/revetment-" << std::hex << fnv1a64(key.str()) << ".state";
  return name.str();
}

#ifdef ARMORFLOW_DEM_HAS_REVETMENT
// The core's scenario hook (ScenarioRegistry.hpp): settle with the DEM section's contact
// parameters, gravity and threads.
SceneBuilder readRevetmentConfig(const config::Config& config) {
  const RevetmentSettings base = readRevetmentSettings(config);
  const bool settleRolling = config.boolean("revetment.settle.rolling_resistance");
  return [base, settleRolling](Scene& scene, const DemSettings& dem) {
    RevetmentSettings s = base;
    s.settleContact = dem.stone;
    s.settleWallContact = dem.wall;
    s.settleRollingResistance = dem.rollingResistance && settleRolling;
    s.threads = dem.threads;
    s.cacheFile = dem.buildCacheFile;
    scene.setGravity(dem.gravity);
    buildRevetment(s, scene);
  };
}
#endif

}  // namespace armorflow::dem
