#include "armorflow/dem/PorosityConfig.hpp"

#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/dem/PorosityMethod.hpp"

namespace armorflow::dem {

void declarePorosityConfig(config::Schema& schema) {
  std::string doc = "porosity method:";
  for (const auto& m : porosityMethods()) {
    doc.append(" ").append(m.name).append(" = ").append(m.description).append(";");
  }
  schema.choice("porosity.method", std::string("exact"), porosityMethodNames(), doc);
  schema.number(
      "porosity.min_porosity", 0.05, 1e-3, 0.9, "-",
      "porosity is clamped to at least this value (counted, warned); PFC3D CCFD uses 0.05");
  schema.number("porosity.smoothing_length", 0.0, 0.0, 10.0, "m",
                "standard deviation of the conservative Gaussian smoothing kernel; 0 = off "
                "(use about one stone size, 0.1 m, when cells are smaller than stones)");
  schema.number("porosity.samples_per_radius", 8.0, 1.0, 64.0, "-",
                "line-sampling density for clump overlaps (ball radius / line spacing)");
}

PorositySettings readPorositySettings(const config::Config& config) {
  PorositySettings s;
  s.method = config.string("porosity.method");
  s.minPorosity = config.number("porosity.min_porosity");
  s.smoothingLength = config.number("porosity.smoothing_length");
  s.samplesPerRadius = config.number("porosity.samples_per_radius");
  return s;
}

config::Schema demSectionSchema() {
  config::Schema s, p;
  declareDemConfig(s);
  declarePorosityConfig(p);
  s.merge(p);  // its keys are "porosity.*"
  return s;
}

}  // namespace armorflow::dem
