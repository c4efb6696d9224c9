// Settings and config binding: bad values fail with armorflow::Error(ExitCode::Config) whose
// message names the key, the value and what was expected; registries list their valid names; a
// config document round-trips into a model.
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/dem/DemModel.hpp"
#include "armorflow/dem/ScenarioRegistry.hpp"

using namespace armorflow;
using namespace armorflow::dem;

namespace {

std::string configErrorOf(const DemSettings& s) {
  try {
    DemModel m(s);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    return e.what();
  }
  ADD_FAILURE() << "expected a config error";
  return {};
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

config::Schema fullSchema() {
  config::Schema dem, full;
  declareDemConfig(dem);
  full.merge(dem, "dem");
  return full;
}

}  // namespace

TEST(Settings, UnknownContactModelListsValidNames) {
  DemSettings s;
  s.contactModel = "hertz";
  const std::string m = configErrorOf(s);
  EXPECT_TRUE(contains(m, "dem.contact.model")) << m;
  EXPECT_TRUE(contains(m, "'hertz'")) << m;
  EXPECT_TRUE(contains(m, "linear, linear_no_tension")) << m;
}

TEST(Settings, NegativeStiffnessNamesKeyAndValue) {
  DemSettings s;
  s.stone.kn = -1.0;
  std::string m = configErrorOf(s);
  EXPECT_TRUE(contains(m, "dem.contact.stone.kn = -1")) << m;
  EXPECT_TRUE(contains(m, "N/m")) << m;
  s.stone.kn = 1e4;
  s.wall.betaN = 1.5;
  m = configErrorOf(s);
  EXPECT_TRUE(contains(m, "dem.contact.wall.beta_n = 1.5")) << m;
}

TEST(Settings, UnknownScenarioListsValidNames) {
  DemSettings s;
  s.scenario = "sandpile";
  const std::string m = configErrorOf(s);
  EXPECT_TRUE(contains(m, "dem.scenario = 'sandpile'")) << m;
  EXPECT_TRUE(contains(m, "particles, lattice_bed")) << m;
}

TEST(Settings, ConfigValidationNamesKeyAndValue) {
  const auto doc = config::Document::fromString(
      "dem:\n  contact:\n    model: hertz\n    stone:\n      kn: -5\n", "test.yaml");
  const auto issues = config::validate(doc, fullSchema());
  ASSERT_EQ(issues.size(), 2u);
  std::string all;
  for (const auto& i : issues) all += i.message + "\n";
  EXPECT_TRUE(contains(all, "dem.contact.model")) << all;
  EXPECT_TRUE(contains(all, "hertz")) << all;
  EXPECT_TRUE(contains(all, "linear_no_tension")) << all;
  EXPECT_TRUE(contains(all, "dem.contact.stone.kn")) << all;
  EXPECT_TRUE(contains(all, "-5")) << all;
}

TEST(Settings, EveryNumericKeyHasAUnitAndADescription) {
  const config::Schema schema = fullSchema();
  for (const auto& k : schema.keys()) {
    EXPECT_FALSE(k.doc.empty()) << k.key;
    if (k.type == config::Type::Number || k.type == config::Type::Vector3) {
      EXPECT_FALSE(k.unit.empty()) << k.key;
    }
  }
}

TEST(Settings, ConfigBuildsTheParticlesScenario) {
  const auto doc = config::Document::fromString(R"(
dem:
  scenario: particles
  contact:
    stone: {kn: 2.0e5, mu: 0.3}
    rolling_resistance: true
  particles:
    - {position: [0, 0, 0.02], radius: 0.01}
    - {position: [0.05, 0, 0.02], radius: 0.01, density: 2300, velocity: [0.1, 0, 0]}
  walls:
    planes:
      - {point: [0, 0, 0], normal: [0, 0, 1]}
    polygons:
      - {vertices: [0, 0, 0.1, 1, 0, 0.1, 0, 1, 0.1]}
)",
                                                "test.yaml");
  const config::Schema schema = fullSchema();
  config::validateOrThrow(doc, schema);
  const DemSettings s = readDemSettings(config::Config(doc, schema, "dem."));
  EXPECT_EQ(s.stone.kn, 2.0e5);
  EXPECT_EQ(s.stone.mu, 0.3);
  EXPECT_EQ(s.wall.kn, 1.0e4);  // default
  EXPECT_TRUE(s.rollingResistance);
  DemModel m(s);
  ASSERT_EQ(m.bodyCount(), 2u);
  EXPECT_EQ(m.scene().walls().size(), 2u);
  const auto b = m.bodies();
  EXPECT_EQ(b[1].density, 2300.0);
  EXPECT_EQ(b[0].density, 2650.0);
  EXPECT_EQ(b[1].velocity.x(), 0.1);
  EXPECT_NEAR(b[0].diameter, 0.02, 1e-15);
  // Automatic time step (TimeStep.hpp): safety × min over bodies of sqrt(m / k_n) and
  // sqrt(m_t / k_s) with m_t = m / 3.5 for a sphere; here k_n = 2e5 and the lighter sphere wins.
  const double mass = 2300.0 * 4.0 / 3.0 * M_PI * 1e-6;
  EXPECT_NEAR(m.timeStep(), 0.2 * std::sqrt(mass / 2.0e5), 1e-12 * m.timeStep());
  EXPECT_DOUBLE_EQ(m.criticalTimeStep(), m.timeStep());
}

TEST(Settings, PolygonVerticesAreReadAsValidationReadsThem) {
  // As the prism corners of the CFD (tests/cfd Obstacles.PrismCornerIsReadAsValidationReadsIt,
  // found by fuzzing): "0x10" and " 0.1" pass validation (std::stod) and must read back, not
  // throw yaml-cpp's TypedBadConversion out of readDemSettings.
  const auto doc = config::Document::fromString(R"(
dem:
  scenario: particles
  particles:
    - {position: [0, 0, 0.02], radius: 0.01}
  walls:
    polygons:
      - {vertices: [0, 0, ' 0.1', 0x1, 0, 0.1, 0, 1, 0.1]}
)",
                                                "hex.yaml");
  const config::Schema schema = fullSchema();
  config::validateOrThrow(doc, schema);
  const DemSettings s = readDemSettings(config::Config(doc, schema, "dem."));
  ASSERT_EQ(s.polygons.size(), 1u);
  ASSERT_EQ(s.polygons[0].vertices.size(), 3u);
  EXPECT_EQ(s.polygons[0].vertices[0].z(), 0.1);
  EXPECT_EQ(s.polygons[0].vertices[1].x(), 1.0);
}

TEST(Registry, EveryEntryBuildsAModelOfItsName) {
  EXPECT_GE(contactModelRegistry().size(), 2u);
  for (const auto& e : contactModelRegistry()) {
    EXPECT_FALSE(e.description.empty());
    const auto m = e.factory(ContactParams{}, ContactParams{}, false);
    EXPECT_EQ(m->name(), e.name);
  }
  for (const auto& e : scenarioRegistry()) EXPECT_FALSE(e.description.empty()) << e.name;
}

TEST(Facade, ExternalLoadsByIdAndErrors) {
  DemSettings s;
  s.gravity = Vec3::Zero();
  s.particles = {SphereSpec{Vec3(0, 0, 0), 0.01, 2000.0, Vec3::Zero()},
                 SphereSpec{Vec3(1, 0, 0), 0.01, 2000.0, Vec3::Zero()}};
  DemModel m(s);
  const auto ids = m.bodies();
  m.setExternalLoads({ExternalLoad{ids[1].id, Vec3(0, 0, 1e-3), Vec3::Zero()}});
  m.advance(100);
  const auto after = m.bodies();
  EXPECT_EQ(after[0].velocity, Vec3::Zero());
  EXPECT_NEAR(after[1].velocity.z(), 1e-3 / after[1].mass * 100 * m.timeStep(), 1e-12);
  EXPECT_THROW(m.setExternalLoads({ExternalLoad{999, Vec3::Zero(), Vec3::Zero()}}), Error);
  try {
    m.setExternalLoads({ExternalLoad{ids[0].id, Vec3(NAN, 0, 0), Vec3::Zero()}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    EXPECT_TRUE(contains(e.what(), "body id 0")) << e.what();
  }
}
