#pragma once
// Config binding of the DEM engine. Keys are declared without the "dem." prefix; the coupler
// merges them under "dem." (Schema::merge(s, "dem")) and passes a Config with prefix "dem.".
// Every key has a unit and a range; the reference table is docs/dem.md.
#include "armorflow/common/Config.hpp"
#include "armorflow/dem/DemSettings.hpp"

namespace armorflow::dem {

void declareDemConfig(config::Schema& schema);
DemSettings readDemSettings(const config::Config& config);

// Checks settings filled in code (a config is already range-checked by its schema). Throws
// armorflow::Error(ExitCode::Config) naming the key (dem.…), the value and what was expected.
void validateDemSettings(const DemSettings& settings);

}  // namespace armorflow::dem
