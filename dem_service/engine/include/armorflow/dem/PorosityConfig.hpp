#pragma once
// Configuration keys of the porosity computation (without a prefix; the DEM service merges them
// under "dem."): porosity.method, porosity.min_porosity, porosity.smoothing_length,
// porosity.samples_per_radius. See docs/porosity.md.
#include "armorflow/common/Config.hpp"
#include "armorflow/dem/Porosity.hpp"

namespace armorflow::dem {

void declarePorosityConfig(config::Schema& schema);
PorositySettings readPorositySettings(const config::Config& config);

// The schema of a run config's DEM section: the engine's keys (declareDemConfig) plus the
// porosity keys above. What the DEM service validates its section against, and the benches too.
config::Schema demSectionSchema();

}  // namespace armorflow::dem
