#pragma once
// Configuration of the revetment builder. Keys are declared without prefix; the DEM section
// merges them under "revetment." (so "dem.revetment.slope" in a run config), and
// readRevetmentSettings() reads "revetment.<key>" from the DEM section's Config. The contact
// parameters used for settling are those of the DEM section (dem.contact.*) when built through the
// "revetment" scenario. Keys, units and ranges: docs/revetment.md.
#include "armorflow/common/Config.hpp"
#include "armorflow/dem/RevetmentSettings.hpp"

namespace armorflow::dem {

void declareRevetmentConfig(config::Schema& schema);
RevetmentSettings readRevetmentSettings(const config::Config& config);

}  // namespace armorflow::dem
