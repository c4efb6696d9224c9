// Config binding: defaults, reading under the coupler's prefix, and refusals that name key and
// value (and, for names, the valid choices).
#include <gtest/gtest.h>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/fluid/DragLawRegistry.hpp"
#include "armorflow/fluid/ForceConfig.hpp"

using namespace armorflow;
using namespace armorflow::fluid;
namespace cfg = armorflow::config;

namespace {
cfg::Schema forceSchema() {
  cfg::Schema s;
  declareForceConfig(s);
  return s;
}
cfg::Schema coupledSchema() {
  cfg::Schema s;
  s.merge(forceSchema(), "coupling.forces");  // merge adds the dot
  return s;
}
std::string refusal(const std::string& yaml, const cfg::Schema& schema) {
  const auto doc = cfg::Document::fromString(yaml, "test.yaml");
  try {
    cfg::validateOrThrow(doc, schema);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ForceConfig, DefaultsEqualTheStructDefaults) {
  const auto schema = forceSchema();
  const auto doc = cfg::Document::fromString("{}");
  cfg::validateOrThrow(doc, schema);
  const ForceSettings s = readForceSettings(cfg::Config(doc, schema));
  const ForceSettings d;
  EXPECT_EQ(s.dragLaw, d.dragLaw);
  EXPECT_EQ(s.dragCorrectionFactor, d.dragCorrectionFactor);
  EXPECT_EQ(s.interpolation, d.interpolation);
  EXPECT_EQ(s.minPorosity, d.minPorosity);
  EXPECT_EQ(s.addedMass.coefficient, d.addedMass.coefficient);
  EXPECT_EQ(s.history.maxSamples, d.history.maxSamples);
  EXPECT_EQ(s.turbulentDispersion.seed, d.turbulentDispersion.seed);
  EXPECT_FALSE(s.lift.enabled);
  EXPECT_EQ(s.lift.coefficient, 1.0);
  EXPECT_FALSE(s.bedLift.enabled);
  EXPECT_EQ(s.bedLift.coefficient, 0.2);
  EXPECT_TRUE(s.wallCorrection.walls.empty());
  // Every key is documented with a description.
  for (const auto& k : schema.keys()) EXPECT_FALSE(k.doc.empty()) << k.key;
}

TEST(ForceConfig, ReadsUnderTheCouplerPrefix) {
  const auto schema = coupledSchema();
  const auto doc = cfg::Document::fromString(R"(
coupling:
  forces:
    drag: {law: huilin_gidaspow, correction_factor: 1.3}
    interpolation: trilinear
    min_porosity: 0.25
    added_mass: {enabled: true, coefficient: 0.6}
    history: {enabled: true, window: 0.2, max_samples: 50}
    wall_correction:
      enabled: true
      walls:
        - {point: [0, 0, 0], normal: [0, 0, 1]}
        - {point: [0, 1.47, 0], normal: [0, -1, 0]}
    turbulent_dispersion: {enabled: true, correlation_time: 0.02, seed: 99, admittance: vickery}
    bed_lift: {enabled: true, coefficient: 0.178}
)",
                                             "flume.yaml");
  cfg::validateOrThrow(doc, schema);
  const ForceSettings s = readForceSettings(cfg::Config(doc, schema, "coupling.forces."));
  EXPECT_EQ(s.dragLaw, "huilin_gidaspow");
  EXPECT_DOUBLE_EQ(s.dragCorrectionFactor, 1.3);
  EXPECT_EQ(s.interpolation, InterpolationMethod::Trilinear);
  EXPECT_DOUBLE_EQ(s.minPorosity, 0.25);
  EXPECT_TRUE(s.addedMass.enabled);
  EXPECT_DOUBLE_EQ(s.addedMass.coefficient, 0.6);
  EXPECT_EQ(s.history.maxSamples, 50u);
  ASSERT_EQ(s.wallCorrection.walls.size(), 2u);
  EXPECT_EQ(s.wallCorrection.walls[1].normal, Vec3(0, -1, 0));
  EXPECT_DOUBLE_EQ(s.turbulentDispersion.correlationTime, 0.02);
  EXPECT_EQ(s.turbulentDispersion.seed, 99u);
  EXPECT_EQ(s.turbulentDispersion.admittance, Admittance::Vickery);
  EXPECT_TRUE(usesTurbulentAdmittance(s));
  EXPECT_TRUE(s.bedLift.enabled);
  EXPECT_DOUBLE_EQ(s.bedLift.coefficient, 0.178);
  EXPECT_FALSE(usesTurbulentAdmittance(ForceSettings{}));
}

TEST(ForceConfig, UnknownDragLawListsValidNames) {
  const std::string m =
      refusal("coupling:\n  forces:\n    drag:\n      law: felice\n", coupledSchema());
  EXPECT_NE(m.find("coupling.forces.drag.law"), std::string::npos) << m;
  EXPECT_NE(m.find("felice"), std::string::npos) << m;
  for (const auto& name : dragLawNames()) EXPECT_NE(m.find(name), std::string::npos) << m;
}

TEST(ForceConfig, OutOfRangeValuesNameKeyAndValue) {
  const auto schema = coupledSchema();
  const std::string m = refusal(
      "coupling:\n  forces:\n    drag: {correction_factor: -1}\n    min_porosity: 1.5\n"
      "    history: {window: 0}\n    bed_lift: {coefficient: -0.2}\n",
      schema);
  EXPECT_NE(m.find("coupling.forces.drag.correction_factor' = '-1'"), std::string::npos) << m;
  EXPECT_NE(m.find("coupling.forces.min_porosity' = '1.5'"), std::string::npos) << m;
  EXPECT_NE(m.find("coupling.forces.history.window' = '0'"), std::string::npos) << m;
  EXPECT_NE(m.find("coupling.forces.bed_lift.coefficient' = '-0.2'"), std::string::npos) << m;
  EXPECT_NE(m.find("4 problems"), std::string::npos) << m;
  const std::string typo = refusal("coupling:\n  forces:\n    lfit: {enabled: true}\n", schema);
  EXPECT_NE(typo.find("did you mean 'lift'"), std::string::npos) << typo;
  const std::string interp = refusal("coupling:\n  forces:\n    interpolation: cubic\n", schema);
  EXPECT_NE(interp.find("centre, trilinear"), std::string::npos) << interp;
  const std::string adm =
      refusal("coupling:\n  forces:\n    turbulent_dispersion: {admittance: davenport}\n", schema);
  EXPECT_NE(adm.find("coupling.forces.turbulent_dispersion.admittance"), std::string::npos) << adm;
  EXPECT_NE(adm.find("davenport"), std::string::npos) << adm;
  EXPECT_NE(adm.find("none, vickery"), std::string::npos) << adm;
}

TEST(ForceConfig, ProgrammaticSettingsAreValidated) {
  ForceSettings s;
  s.minPorosity = 0.0;
  try {
    validateForceSettings(s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    EXPECT_NE(std::string(e.what()).find("'min_porosity' = 0"), std::string::npos) << e.what();
  }
  s = ForceSettings{};
  s.dragLaw = "newton";
  EXPECT_THROW(validateForceSettings(s), Error);
  s = ForceSettings{};
  s.wallCorrection.walls.push_back({Vec3::Zero(), Vec3::Zero()});
  EXPECT_THROW(validateForceSettings(s), Error);
  s = ForceSettings{};
  EXPECT_EQ(admittanceFromString("vickery"), Admittance::Vickery);
  EXPECT_EQ(toString(Admittance::None), "none");
  try {
    admittanceFromString("davenport");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    EXPECT_NE(std::string(e.what()).find(
                  "'turbulent_dispersion.admittance' = 'davenport': expected one of none, vickery"),
              std::string::npos)
        << e.what();
  }
  s.turbulentDispersion.admittance = static_cast<Admittance>(7);  // e.g. from a bad cast
  EXPECT_THROW(validateForceSettings(s), Error);
}
