#include "armorflow/coupling/EngineSchemas.hpp"

#include "armorflow/cfd/CfdConfig.hpp"
#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/fluid/ForceConfig.hpp"

namespace armorflow::coupling {

void addEngineSchemas(config::Schema& s, const std::string& cfdSolver) {
  config::Schema dem;
  dem::declareDemConfig(dem);
  s.merge(dem, "dem");
  if (cfdSolver == "external") {
    s.opaque("cfd", "the external CFD solver's own section, passed on unvalidated");
  } else {
    config::Schema cfd;
    cfd::declareCfdConfig(cfd);
    s.merge(cfd, "cfd");
  }
  config::Schema forces;
  fluid::declareForceConfig(forces);
  s.merge(forces, "coupling.forces");
}

void checkEngineSections(const config::Document& doc, const config::Schema& s,
                         const GridSpec& grid, const std::string& cfdSolver) {
  (void)grid;
  dem::validateDemSettings(dem::readDemSettings(config::Config(doc, s, "dem.")));
  if (cfdSolver != "external") (void)cfd::readCfdSettings(config::Config(doc, s, "cfd."));
  (void)fluid::readForceSettings(config::Config(doc, s, "coupling.forces."));
}

}  // namespace armorflow::coupling
