#pragma once
// Config binding of the CFD engine: the keys of the "cfd." section (declared here without the
// prefix; the coupler merges them under "cfd."). The grid itself comes separately as a GridSpec.
#include "armorflow/cfd/CfdSettings.hpp"
#include "armorflow/common/Config.hpp"

namespace armorflow::cfd {

void declareCfdConfig(armorflow::config::Schema& schema);
// Reads a validated configuration (keys relative to the Config's prefix). Cross-key checks
// (e.g. an inlet profile along the inlet normal) throw armorflow::Error(ExitCode::Config).
CfdSettings readCfdSettings(const armorflow::config::Config& cfg);

}  // namespace armorflow::cfd
