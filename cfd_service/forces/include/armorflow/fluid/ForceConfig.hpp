#pragma once
// Config binding of the force model. Keys are declared without a prefix; the coupler merges them
// under "coupling.forces." (Schema::merge) and reads them through a Config with that prefix.
#include "armorflow/common/Config.hpp"
#include "armorflow/fluid/ForceSettings.hpp"

namespace armorflow::fluid {

// Declares every key with type, range or choices, default, unit and description
// (docs/forces.md lists them).
void declareForceConfig(armorflow::config::Schema& schema);

// Reads the settings from a validated config (with or without prefix) and checks them with
// validateForceSettings; errors are armorflow::Error(Config) naming key and value.
ForceSettings readForceSettings(const armorflow::config::Config& config);

}  // namespace armorflow::fluid
