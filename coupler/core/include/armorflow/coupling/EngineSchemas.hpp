#pragma once
// Hooks to the engines' own config declarations (each engine owns its keys and checks).
#include <string>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/GridSpec.hpp"

namespace armorflow::coupling {

// Adds "dem.*", "cfd.*" (or an opaque "cfd" for an external solver) and "coupling.forces.*".
void addEngineSchemas(config::Schema& s, const std::string& cfdSolver);
// Reads the engine sections once (semantic checks beyond the schema, e.g. probes inside the grid).
void checkEngineSections(const config::Document& doc, const config::Schema& s,
                         const GridSpec& grid, const std::string& cfdSolver);

}  // namespace armorflow::coupling
