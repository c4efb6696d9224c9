#pragma once
// The DEM section of a run config, as the benches in bench/dem read it: loaded with --set style
// overrides, validated against the DEM section's schema (dem::demSectionSchema, what the DEM
// service checks), its settings with the run's gravity. Header-only, for the benches.
#include <string>
#include <vector>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/dem/DemSettings.hpp"
#include "armorflow/dem/PorosityConfig.hpp"

namespace armorflow::bench {

struct DemSection {
  std::string yaml;  // the section as emitted (the build-cache key's text)
  config::Document doc;
  config::Schema schema;
  dem::DemSettings settings;
  config::Config config() const { return config::Config(doc, schema); }
};

// Throws armorflow::Error(Config) naming the file for a missing section or an invalid key.
inline DemSection loadDemSection(const std::string& path,
                                 const std::vector<std::string>& overrides) {
  const auto run = config::Document::load(path, overrides);
  const YAML::Node dem = run.at("dem");
  if (!dem) throw configError(path + ": no 'dem' section");
  YAML::Emitter out;
  out << dem;
  DemSection s{out.c_str(),
               config::Document::fromString(out.c_str(), path + " (dem)"),
               dem::demSectionSchema(),
               {}};
  config::validateOrThrow(s.doc, s.schema);
  s.settings = dem::readDemSettings(s.config());
  const YAML::Node g = run.at("gravity");
  if (g && g.IsSequence() && g.size() == 3)
    s.settings.gravity = Vec3(g[0].as<double>(), g[1].as<double>(), g[2].as<double>());
  return s;
}

}  // namespace armorflow::bench
