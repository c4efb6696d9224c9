#include "armorflow/dem/ScenarioRegistry.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/RigidShape.hpp"
#include "armorflow/dem/Scene.hpp"

namespace armorflow::dem {
namespace {

// splitmix64 (Steele, Lea & Flood 2014): a tiny generator whose output is the same on every
// platform (std:: distributions are not), so a seed gives the same bed everywhere.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)

 private:
  std::uint64_t s_;
};

// Uniformly distributed rotation (Shoemake 1992, Graphics Gems III).
Quat randomRotation(SplitMix64& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double t2 = 2.0 * std::numbers::pi * u2, t3 = 2.0 * std::numbers::pi * u3;
  return Quat(b * std::cos(t3), a * std::sin(t2), a * std::cos(t2), b * std::sin(t3));
}

void buildParticles(Scene& scene, const DemSettings& s) {
  for (const auto& p : s.particles) scene.addSphere(p.position, p.radius, p.density, p.velocity);
}

void buildLatticeBed(Scene& scene, const DemSettings& s) {
  const LatticeBedSpec& L = s.latticeBed;
  const bool clumps = !L.clumpBalls.empty();
  const RigidShape shape = clumps ? RigidShape::clump(L.clumpBalls, L.density, s.clumpResolution)
                                  : RigidShape::sphere(L.radius, L.density);
  SplitMix64 rng(s.seed);
  for (int k = 0; k < L.counts[2]; ++k)
    for (int j = 0; j < L.counts[1]; ++j)
      for (int i = 0; i < L.counts[0]; ++i) {
        const Vec3 site = L.origin + Vec3(i * L.spacing.x(), j * L.spacing.y(), k * L.spacing.z());
        Vec3 v;
        for (int d = 0; d < 3; ++d) v[d] = L.jitterVelocity * (rng.uniform() - 0.5);
        const Quat q = clumps ? randomRotation(rng) : Quat::Identity();
        // The clump's centre of mass sits on the site.
        const Vec3 origin = site - q * shape.centroidInDefinition();
        scene.addBody(shape, origin, q, v);
      }
  scene.addPlane(Vec3(L.boxLo.x(), 0, 0), Vec3(1, 0, 0));
  scene.addPlane(Vec3(L.boxHi.x(), 0, 0), Vec3(-1, 0, 0));
  scene.addPlane(Vec3(0, L.boxLo.y(), 0), Vec3(0, 1, 0));
  scene.addPlane(Vec3(0, L.boxHi.y(), 0), Vec3(0, -1, 0));
  scene.addPlane(Vec3(0, 0, L.boxLo.z()), Vec3(0, 0, 1));
}

void buildCustom(Scene& scene, const DemSettings& s) {
  if (!s.customBuilder)
    throw configError("dem.scenario = 'custom' needs DemSettings::customBuilder (set in code)");
  s.customBuilder(scene, s);
}

#ifdef ARMORFLOW_DEM_HAS_REVETMENT
void buildRevetment(Scene& scene, const DemSettings& s) {
  if (!s.customBuilder)
    throw configError(
        "dem.scenario = 'revetment': the revetment settings were not read "
        "(readDemSettings sets them from dem.revetment.*)");
  s.customBuilder(scene, s);
}
#endif

// The table. Add a scenario here (and nowhere else).
constexpr std::array kRegistry = {
    ScenarioEntry{"particles", &buildParticles,
                  "explicit list of spheres (dem.particles: position, radius, density, velocity)"},
    ScenarioEntry{"lattice_bed", &buildLatticeBed,
                  "spheres or clumps on a lattice in a box of 5 planes with random start "
                  "velocities (defaults: the bed32k benchmark)"},
    ScenarioEntry{"custom", &buildCustom, "a builder given in code (DemSettings::customBuilder)"},
#ifdef ARMORFLOW_DEM_HAS_REVETMENT
    ScenarioEntry{"revetment", &buildRevetment,
                  "armour-stone revetment from the revetment builder (dem.revetment.*)"},
#endif
};

}  // namespace

std::span<const ScenarioEntry> scenarioRegistry() { return kRegistry; }

std::vector<std::string> scenarioNames() {
  std::vector<std::string> names;
  for (const auto& e : kRegistry) names.emplace_back(e.name);
  return names;
}

void buildScenario(Scene& scene, const DemSettings& settings) {
  const ScenarioEntry* entry = nullptr;
  for (const auto& e : kRegistry)
    if (e.name == settings.scenario) entry = &e;
  if (!entry) {
    std::string valid;
    for (const auto& e : kRegistry) valid += (valid.empty() ? "" : ", ") + std::string(e.name);
    throw configError("dem.scenario = '" + settings.scenario +
                      "': unknown scenario; valid scenarios: " + valid);
  }
  entry->build(scene, settings);
  for (const auto& p : settings.planes) scene.addPlane(p.point, p.normal);
  for (const auto& p : settings.polygons) scene.addPolygon(p.vertices);
}

}  // namespace armorflow::dem
