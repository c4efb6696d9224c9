#pragma once
// The registry of scenarios DemModel can build: one checked-in table (ScenarioRegistry.cpp) of
// name, builder and one-line description. Config key dem.scenario selects an entry by name.
//
// "revetment" is listed only when the revetment builder is compiled in: its CMake fragment
// (dem_service/engine/porosity_builder.cmake) then defines ARMORFLOW_DEM_HAS_REVETMENT for
// armorflow_dem and provides the two hooks declared below.
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "armorflow/common/Config.hpp"
#include "armorflow/dem/DemSettings.hpp"

namespace armorflow::dem {

class Scene;

using ScenarioFunction = void (*)(Scene& scene, const DemSettings& settings);

struct ScenarioEntry {
  std::string_view name;
  ScenarioFunction build;
  std::string_view description;
};

std::span<const ScenarioEntry> scenarioRegistry();
std::vector<std::string> scenarioNames();

// Builds settings.scenario into `scene`, then adds settings.planes and settings.polygons. An
// unknown name throws armorflow::Error(ExitCode::Config) with the valid names.
void buildScenario(Scene& scene, const DemSettings& settings);

#ifdef ARMORFLOW_DEM_HAS_REVETMENT
// Hooks implemented by the revetment builder (Revetment*.cpp):
// its config keys, declared without prefix under "revetment." of the DEM section,
void declareRevetmentConfig(config::Schema& schema);
// and a builder with its settings read from those keys — `config` is the DEM config, so they are
// read as "revetment.<key>" — stored in DemSettings::customBuilder; the "revetment" scenario calls
// it.
SceneBuilder readRevetmentConfig(const config::Config& config);
#endif

}  // namespace armorflow::dem
