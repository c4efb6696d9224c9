#pragma once
// Configuration of the revetment builder. Keys are declared without prefix; the DEM section
// merges them under "revetment." (so "dem.revetment.slope" in a run config), and
// readRevetmentSettings() reads "revetment.<key>" from the DEM section's Config. The contact
// parameters used for settling are those of the DEM section (dem.contact.*) when built through the
// "revetment" scenario. Keys, units and ranges: docs/revetment.md.
#include <string>

#include "armorflow/common/Config.hpp"
#include "armorflow/dem/RevetmentSettings.hpp"

namespace armorflow::dem {

void declareRevetmentConfig(config::Schema& schema);
RevetmentSettings readRevetmentSettings(const config::Config& config);

// The settled-revetment cache file for a dem section: keyed by the section's YAML, the run's
// gravity and the calling executable (path, size, modification time), so a rebuilt or other
// binary and any changed DEM key settle anew. Folder: $ARMORFLOW_CACHE_DIR, else
// $XDG_CACHE_HOME/armorflow, else $HOME/.cache/armorflow; "" when none of them is set.
std::string revetmentCacheFile(const std::string& sectionYaml, const Vec3& gravity);

}  // namespace armorflow::dem
