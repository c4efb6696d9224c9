#include "armorflow/coupling/EngineSchemas.hpp"

#include "armorflow/cfd/CfdConfig.hpp"
#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/dem/PorosityConfig.hpp"
#include "armorflow/fluid/ForceConfig.hpp"

namespace armorflow::coupling {
namespace {
// The sections as the engines declare them (the services validate with these).
config::Schema demSection() {
  config::Schema dem, porosity;
  dem::declareDemConfig(dem);
  dem::declarePorosityConfig(porosity);
  dem.merge(porosity);  // its keys are "porosity.*"
  return dem;
}
config::Schema cfdSection() {
  config::Schema cfd;
  cfd::declareCfdConfig(cfd);
  return cfd;
}
config::Schema forceSection() {
  config::Schema f;
  fluid::declareForceConfig(f);
  return f;
}
}  // namespace

void addEngineSchemas(config::Schema& s, const std::string& cfdSolver) {
  // One source of truth for shared physical settings: the run level (the coupler sends them to
  // both services in RunSetup, which override the sections' own defaults).
  config::Schema dem = demSection();
  dem.remove("gravity", "gravity is set once for the whole run at the top level ('gravity')");
  s.merge(dem, "dem");
  if (cfdSolver == "external") {
    s.opaque("cfd", "the external CFD solver's own section, passed on unvalidated");
  } else {
    config::Schema cfd = cfdSection();
    cfd.remove("gravity", "gravity is set once for the whole run at the top level ('gravity')");
    cfd.remove("fluid.density", "the fluid is set once for the whole run: 'fluid.density'");
    cfd.remove("fluid.viscosity", "the fluid is set once for the whole run: 'fluid.viscosity'");
    s.merge(cfd, "cfd");
  }
  s.merge(forceSection(), "coupling.forces");
}

void checkEngineSections(const config::Document& doc, const config::Schema& s,
                         const GridSpec& grid, const std::string& cfdSolver) {
  (void)s;
  (void)grid;
  // The engines' sections as they declare them, built once (thread-safe static initialisation).
  static const config::Schema full = [] {
    config::Schema f;
    f.merge(demSection(), "dem");
    f.merge(cfdSection(), "cfd");
    f.merge(forceSection(), "coupling.forces");
    return f;
  }();
  dem::validateDemSettings(dem::readDemSettings(config::Config(doc, full, "dem.")));
  (void)dem::readPorositySettings(config::Config(doc, full, "dem."));
  if (cfdSolver != "external") (void)cfd::readCfdSettings(config::Config(doc, full, "cfd."));
  fluid::validateForceSettings(fluid::readForceSettings(config::Config(doc, full, "coupling.forces.")));
}

}  // namespace armorflow::coupling
