#pragma once
// Configuration of the revetment builder. Keys are declared without prefix; the DEM section
// merges them under "revetment." (so "dem.revetment.slope" in a run config), and
// readRevetmentSettings() reads "revetment.<key>" from the DEM section's Config. The contact
// parameters used for settling are those of the DEM section (dem.contact.*) when built through the
// "revetment" scenario. Keys, units and ranges: docs/revetment.md.
#include <cstdint>
#include <optional>
#include <string>

#include "armorflow/common/Config.hpp"
#include "armorflow/dem/RevetmentSettings.hpp"

namespace armorflow::dem {

void declareRevetmentConfig(config::Schema& schema);
RevetmentSettings readRevetmentSettings(const config::Config& config);

// The settled-revetment cache file for a dem section: keyed by the section's YAML, the run's
// gravity and the contents of `executable` (the calling one by default), so a changed binary and
// any changed DEM key settle anew, while a copy of the same binary elsewhere shares the layer.
// Folder: $ARMORFLOW_CACHE_DIR, else $XDG_CACHE_HOME/armorflow, else $HOME/.cache/armorflow;
// "" when none of them is set or the executable cannot be read.
std::string revetmentCacheFile(const std::string& sectionYaml, const Vec3& gravity,
                               const std::string& executable = "/proc/self/exe");

// FNV-1a of a file's bytes; nullopt when it cannot be read.
std::optional<std::uint64_t> fileFingerprint(const std::string& path);

}  // namespace armorflow::dem
