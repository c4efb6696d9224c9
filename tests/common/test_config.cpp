// Config documents, --set overrides and schema validation: every message names file:line, key,
// value and what was expected.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "TempDir.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Hash.hpp"

using namespace armorflow;
using namespace armorflow::config;

namespace {
Schema demoSchema() {
  Schema s;
  s.number("dem.contact.kn", 1e8, 1.0, 1e12, "N/m", "normal stiffness");
  s.integer("dem.threads", 2L, 1L, 64L, "threads");
  s.boolean("dem.rolling", false, "rolling resistance");
  s.choice("dem.model", std::string("linear"), {"linear", "rrlinear"}, "contact model");
  s.vector3("grid.spacing", std::nullopt, 1e-5, 10.0, "m", "cell size");
  Schema step;
  step.number("velocity", std::nullopt, -20, 20, "m/s", "inlet");
  step.number("duration", std::nullopt, 0, 1e6, "s", "time");
  s.list("flow.steps", step, 1, 10, "schedule");
  return s;
}
const char* kGood =
    "dem:\n  contact:\n    kn: 2.0e8\n  threads: 2\n  model: rrlinear\n"
    "grid:\n  spacing: [0.1, 0.1, 0.1]\n"
    "flow:\n  steps:\n    - {velocity: 1.0, duration: 40}\n";

std::string firstIssue(const std::string& text, const std::vector<std::string>& sets = {}) {
  const auto doc = Document::fromString(text, "case.yaml", sets);
  const auto issues = validate(doc, demoSchema());
  return issues.empty() ? std::string() : issues.front().message;
}
}  // namespace

TEST(Config, ValidDocumentReadsTypedValuesAndDefaults) {
  const auto doc = Document::fromString(kGood, "case.yaml");
  const Schema s = demoSchema();
  ASSERT_TRUE(validate(doc, s).empty());
  const Config c(doc, s);
  EXPECT_DOUBLE_EQ(c.number("dem.contact.kn"), 2.0e8);
  EXPECT_EQ(c.integer("dem.threads"), 2);
  EXPECT_FALSE(c.boolean("dem.rolling"));  // default
  EXPECT_EQ(c.string("dem.model"), "rrlinear");
  EXPECT_EQ(c.vector3("grid.spacing")[2], 0.1);
  ASSERT_EQ(c.listItems("flow.steps").size(), 1u);
  EXPECT_EQ(itemNumber(c.listItems("flow.steps")[0], "duration"), 40.0);
}

TEST(Config, OutOfRangeNamesFileLineKeyValueAndRange) {
  const std::string msg = firstIssue(std::string(kGood) + "", {});
  EXPECT_TRUE(msg.empty());
  const std::string bad =
      "dem:\n  contact:\n    kn: -5\n"
      "grid:\n  spacing: [0.1, 0.1, 0.1]\nflow:\n  steps:\n    - {velocity: 1, duration: 1}\n";
  const std::string m = firstIssue(bad);
  EXPECT_NE(m.find("case.yaml:3"), std::string::npos) << m;
  EXPECT_NE(m.find("dem.contact.kn"), std::string::npos) << m;
  EXPECT_NE(m.find("'-5'"), std::string::npos) << m;
  EXPECT_NE(m.find("[1, 1e+12] (N/m)"), std::string::npos) << m;
}

TEST(Config, UnknownKeySuggestsTheClosestOne) {
  const std::string bad = std::string(kGood) + "dem_x: 1\n";
  auto doc = Document::fromString(
      "dem:\n  contakt:\n    kn: 1\ngrid:\n  spacing: [1,1,1]\nflow:\n  steps:\n    - {velocity: 1, duration: 1}\n",
      "case.yaml");
  const auto issues = validate(doc, demoSchema());
  ASSERT_FALSE(issues.empty());
  EXPECT_NE(issues[0].message.find("unknown key 'dem.contakt'"), std::string::npos) << issues[0].message;
  EXPECT_NE(issues[0].message.find("did you mean 'contact'"), std::string::npos) << issues[0].message;
  EXPECT_NE(issues[0].message.find("case.yaml:2"), std::string::npos) << issues[0].message;
}

TEST(Config, ChoiceListsTheValidNames) {
  const std::string m = firstIssue(std::string(kGood), {"dem.model=hertz"});
  EXPECT_NE(m.find("--set dem.model=hertz"), std::string::npos) << m;
  EXPECT_NE(m.find("one of: linear, rrlinear"), std::string::npos) << m;
}

TEST(Config, SetOverridesAnyKeyAndIsParsedAsYaml) {
  const auto doc = Document::fromString(kGood, "case.yaml",
                                        {"dem.contact.kn=3e8", "grid.spacing=[0.2, 0.2, 0.2]"});
  const Schema s = demoSchema();
  ASSERT_TRUE(validate(doc, s).empty());
  const Config c(doc, s);
  EXPECT_DOUBLE_EQ(c.number("dem.contact.kn"), 3e8);
  EXPECT_DOUBLE_EQ(c.vector3("grid.spacing")[0], 0.2);
  EXPECT_EQ(doc.where("dem.contact.kn"), "--set dem.contact.kn=3e8");
}

TEST(Config, MissingRequiredKeyAndBadListItem) {
  const auto doc = Document::fromString("flow:\n  steps:\n    - {velocity: 99}\n", "c.yaml");
  const auto issues = validate(doc, demoSchema());
  std::string all;
  for (const auto& i : issues) all += i.message + "\n";
  EXPECT_NE(all.find("'grid.spacing' is required"), std::string::npos) << all;
  EXPECT_NE(all.find("flow.steps[0].velocity"), std::string::npos) << all;
  EXPECT_NE(all.find("flow.steps[0].duration' is required"), std::string::npos) << all;
}

TEST(Config, WrongTypesAreRefused) {
  EXPECT_NE(firstIssue(kGood, {"dem.threads=2.5"}).find("not an integer"), std::string::npos);
  EXPECT_NE(firstIssue(kGood, {"dem.rolling=maybe"}).find("true or false"), std::string::npos);
  EXPECT_NE(firstIssue(kGood, {"grid.spacing=[1, 2]"}).find("wrong length"), std::string::npos);
  EXPECT_NE(firstIssue(kGood, {"dem.contact.kn=abc"}).find("not a number"), std::string::npos);
}

TEST(Config, ValidateOrThrowCollectsEveryProblemWithConfigExitCode) {
  const auto doc = Document::fromString("dem:\n  threads: 0\n  model: x\n", "c.yaml");
  try {
    validateOrThrow(doc, demoSchema());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    const std::string m = e.what();
    EXPECT_NE(m.find("dem.threads"), std::string::npos);
    EXPECT_NE(m.find("dem.model"), std::string::npos);
    EXPECT_NE(m.find("grid.spacing"), std::string::npos);
  }
}

TEST(Config, BrokenYamlNamesTheLine) {
  try {
    Document::fromString("a: 1\nb: [1, 2\n", "broken.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.yaml:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not valid YAML"), std::string::npos);
  }
  EXPECT_THROW(Document::fromString(kGood, "x", {"novalue"}), Error);
  EXPECT_THROW(Document::load("/nonexistent/file.yaml"), Error);
}

TEST(Config, RemovingAKeyKeepsEveryOtherDefault) {
  // Regression: reshuffling KeySpecs once overwrote defaults through yaml-cpp's Node::operator=.
  Schema s;
  s.number("a", 1.0, 0, 10, "m", "a");
  s.number("b", 2.0, 0, 10, "m", "b");
  s.number("c", 3.0, 0, 10, "m", "c");
  s.remove("a", "set elsewhere");
  Schema copy;
  copy = s;
  const auto doc = Document::fromString("{}", "x.yaml");
  const Config c(doc, copy);
  EXPECT_DOUBLE_EQ(c.number("b"), 2.0);
  EXPECT_DOUBLE_EQ(c.number("c"), 3.0);
  const auto bad = Document::fromString("a: 1\n", "x.yaml");
  const auto issues = validate(bad, copy);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].message.find("not accepted here: set elsewhere"), std::string::npos);
}

TEST(Config, KeyThatIsNotANameIsAnIssueNotACrash) {
  // Found by bench/fuzz (fuzz_config): a sequence or map used as a key ("{[1, 2]: x}", or a tag
  // that swallows the ':' as in "{a: 1,!yz: [..]}") threw yaml-cpp's TypedBadConversion out of
  // validation, so `armorflow check` died with an internal error instead of exit code 2.
  EXPECT_EQ(firstIssue(std::string(kGood) + "? [1, 2]\n: 3\n"),
            "case.yaml:11: a key in the top level is '[1, 2]': expected a plain key name");
  EXPECT_EQ(firstIssue("dem:\n  contact: {kn: 2.0e8, [3]: 1}\n"
                       "grid:\n  spacing: [0.1, 0.1, 0.1]\nflow:\n  steps: [{velocity: 1, duration: 1}]\n"),
            "case.yaml:2: a key in 'dem.contact' is '[3]': expected a plain key name");
  // In a list item, with the same message through validateOrThrow (exit code 2).
  const auto doc = Document::fromString(
      "grid:\n  spacing: [0.1, 0.1, 0.1]\nflow:\n  steps:\n    - {velocity: 1, {a: 1}: 2, duration: 1}\n",
      "case.yaml");
  try {
    validateOrThrow(doc, demoSchema());
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    EXPECT_NE(std::string(e.what()).find("case.yaml:5: a key in 'flow.steps[0]' is '{a: 1}': "
                                         "expected a plain key name"),
              std::string::npos)
        << e.what();
  }
}

TEST(Config, ItemNumberListReadsEveryNumberValidationAccepts) {
  // Found by the standalone fuzz driver (fuzz_run_settings_standalone -seed=7, mutation 18578):
  // validation reads numbers with std::stod, which takes "0x10" (16) and a leading blank, but
  // the CFD prism and DEM polygon readers used yaml-cpp's as<double>(), which refuses both, so a
  // config that passed validation threw YAML::TypedBadConversion out of `armorflow check`.
  Schema s;
  Schema prism;
  prism.numberList("yz", std::nullopt, -100, 100, 2, 6, "m", "corners");
  s.list("prisms", prism, 0, 10, "prisms");
  const auto doc =
      Document::fromString("prisms:\n  - {yz: [0.0, 0x10, ' 0.5', 1e1]}\n", "case.yaml");
  ASSERT_TRUE(validate(doc, s).empty());
  const auto items = Config(doc, s).listItems("prisms");
  ASSERT_EQ(items.size(), 1u);
  EXPECT_EQ(itemNumberList(items[0], "yz"), (std::vector<double>{0.0, 16.0, 0.5, 10.0}));
  // Unvalidated input (a service reading its section) is refused with the field named.
  const auto bad = Document::fromString("prisms:\n  - {yz: [1, abc]}\n  - {yz: 3}\n", "bad.yaml");
  const auto badItems = Config(bad, s).listItems("prisms");
  try {
    (void)itemNumberList(badItems[0], "yz");
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    EXPECT_STREQ(e.what(), "list item field 'yz' = '[1, abc]' has a non-number");
  }
  try {
    (void)itemNumberList(badItems[1], "yz");
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "list item field 'yz' must be a list of numbers");
  }
}

TEST(Config, KeyWithADotInItsNameIsRefusedNotDropped) {
  // "fluid.density: 1025" in a file is one YAML key named "fluid.density"; lookups split names
  // at '.', so before this check the value was accepted and never read (the default was used).
  EXPECT_EQ(firstIssue(std::string(kGood) + "dem.threads: 4\n"),
            "case.yaml:11: key 'dem.threads' in the top level has a '.' in its name and would "
            "never be read: write nested sections, dem: {threads: ...} (dotted names are for "
            "--set)");
  EXPECT_EQ(firstIssue("dem:\n  contact: {kn: 2.0e8}\n  contact.kn: 5\n"
                       "grid:\n  spacing: [0.1, 0.1, 0.1]\nflow:\n  steps: [{velocity: 1, duration: 1}]\n"),
            "case.yaml:3: key 'contact.kn' in 'dem' has a '.' in its name and would never be read: "
            "write nested sections, contact: {kn: ...} (dotted names are for --set)");
  const auto doc = Document::fromString(
      "grid:\n  spacing: [0.1, 0.1, 0.1]\nflow:\n  steps:\n    - {velocity: 1, duration: 1, a.b.c: 2}\n",
      "case.yaml");
  const auto issues = validate(doc, demoSchema());
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "flow.steps[0].a.b.c");
  EXPECT_EQ(issues[0].message,
            "case.yaml:5: key 'a.b.c' in 'flow.steps[0]' has a '.' in its name and would never "
            "be read: write nested sections, a: {b: {c: ...}} (dotted names are for --set)");
  // --set takes dotted names and makes nested sections: no issue.
  EXPECT_EQ(firstIssue(kGood, {"dem.threads=4"}), "");
}

// ---------------------------------------------------------------- extends
namespace {
std::string writeFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
  return path;
}
std::string loadError(const std::string& path) {
  try {
    Document::load(path);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    return e.what();
  }
  return "";
}
const char* kBase =
    "dem:\n"                                  // 1
    "  contact:\n"                            // 2
    "    kn: 2.0e8\n"                         // 3
    "  threads: 2\n"                          // 4
    "  model: rrlinear\n"                     // 5
    "grid:\n"                                 // 6
    "  spacing: [0.1, 0.1, 0.1]\n"            // 7
    "flow:\n"                                 // 8
    "  steps:\n"                              // 9
    "    - {velocity: 1.0, duration: 40}\n"   // 10
    "    - {velocity: 1.4, duration: 40}\n";  // 11
}  // namespace

TEST(ConfigExtends, AFileLaysItsKeysOverItsBase) {
  const std::string dir = armorflow::testing::freshTempDir("extends");
  const std::string base = writeFile(dir, "base.yaml", kBase);
  const std::string variant = writeFile(dir, "variants/v.yaml",
                                        "# a variant of ../base.yaml\n"  // 1
                                        "extends: ../base.yaml\n"        // 2
                                        "dem:\n"                         // 3
                                        "  contact: {kn: 3.0e8}\n"       // 4
                                        "  rolling: true\n"              // 5
                                        "flow:\n"                        // 6
                                        "  steps:\n"                     // 7
                                        "    - {velocity: 2.0, duration: 10}\n");
  const Schema s = demoSchema();
  const auto doc = Document::load(variant);
  ASSERT_TRUE(validate(doc, s).empty());
  const Config c(doc, s);
  EXPECT_DOUBLE_EQ(c.number("dem.contact.kn"), 3.0e8);  // laid over
  EXPECT_EQ(c.integer("dem.threads"), 2);               // kept from the base, in the same section
  EXPECT_EQ(c.string("dem.model"), "rrlinear");
  EXPECT_TRUE(c.boolean("dem.rolling"));                // new in the variant
  EXPECT_DOUBLE_EQ(c.vector3("grid.spacing")[1], 0.1);  // a section only the base has
  const auto steps = c.listItems("flow.steps");         // a list replaces the base's whole
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_DOUBLE_EQ(itemNumber(steps[0], "velocity"), 2.0);
  EXPECT_FALSE(doc.at("extends").IsDefined());
  EXPECT_EQ(doc.dump().find("extends"), std::string::npos) << doc.dump();
  EXPECT_EQ(doc.file(), variant);
  // Each key is placed in the file and on the line it came from.
  EXPECT_EQ(doc.where("dem.contact.kn"), variant + ":4");
  EXPECT_EQ(doc.where("dem.rolling"), variant + ":5");
  EXPECT_EQ(doc.where("flow.steps"), variant + ":7");
  EXPECT_EQ(doc.where("dem.threads"), base + ":4");
  EXPECT_EQ(doc.where("grid.spacing"), base + ":7");
  // --set still has the last word.
  const auto set = Document::load(variant, {"dem.threads=4"});
  EXPECT_EQ(Config(set, s).integer("dem.threads"), 4);
  EXPECT_EQ(set.where("dem.threads"), "--set dem.threads=4");

  // A chain: the second variant's base extends the first base in turn.
  const std::string v2 = writeFile(dir, "variants/v2.yaml",
                                   "extends: v.yaml\n"
                                   "dem: {threads: 8, model: linear}\n");
  const auto d2 = Document::load(v2);
  ASSERT_TRUE(validate(d2, s).empty());
  const Config c2(d2, s);
  EXPECT_EQ(c2.integer("dem.threads"), 8);
  EXPECT_EQ(c2.string("dem.model"), "linear");
  EXPECT_DOUBLE_EQ(c2.number("dem.contact.kn"), 3.0e8);
  EXPECT_EQ(c2.listItems("flow.steps").size(), 1u);
  EXPECT_EQ(d2.where("dem.threads"), v2 + ":2");
  EXPECT_EQ(d2.where("dem.contact.kn"), variant + ":4");
  EXPECT_EQ(d2.where("grid.spacing"), base + ":7");
}

TEST(ConfigExtends, ProblemsNameTheFileTheyAreIn) {
  const std::string dir = armorflow::testing::freshTempDir("extends-bad");
  const std::string base =
      writeFile(dir, "base.yaml",
                std::string(kBase) + "dem_x: 1\n");  // 12: unknown, in the base
  const std::string variant = writeFile(dir, "v.yaml",
                                        "extends: base.yaml\n"
                                        "dem:\n"
                                        "  contakt: {kn: 1}\n"  // 3: unknown, in the variant
                                        "  threads: 99\n");     // 4: out of range
  const auto issues = validate(Document::load(variant), demoSchema());
  std::string all;
  for (const auto& i : issues) all += i.message + "\n";
  ASSERT_EQ(issues.size(), 3u) << all;
  EXPECT_NE(all.find(variant + ":3: unknown key 'dem.contakt'"), std::string::npos) << all;
  EXPECT_NE(all.find(variant + ":4"), std::string::npos) << all;
  EXPECT_NE(all.find("'99'"), std::string::npos) << all;
  EXPECT_NE(all.find(base + ":12: unknown key 'dem_x'"), std::string::npos) << all;
}

TEST(ConfigExtends, ABaseThatCannotBeReadOrLeadsBackIsRefusedNamingTheKey) {
  const std::string dir = armorflow::testing::freshTempDir("extends-refused");
  const std::string missing =
      writeFile(dir, "missing.yaml", "# a variant\nextends: nowhere.yaml\n");
  EXPECT_EQ(loadError(missing), missing + ":2: key 'extends' is 'nowhere.yaml', but '" + dir +
                                    "/nowhere.yaml' is not a readable file: expected the path of a "
                                    "base config file, relative to this file");
  const std::string list = writeFile(dir, "list.yaml", "extends: [a.yaml, b.yaml]\n");
  EXPECT_EQ(loadError(list), list +
                                 ":1: key 'extends' is '[a.yaml, b.yaml]': expected the path of "
                                 "a base config file, relative to this file (e.g. extends: "
                                 "flume-1to1.yaml)");
  const std::string self = writeFile(dir, "self.yaml", "extends: ./self.yaml\n");
  EXPECT_EQ(loadError(self), self + ":1: key 'extends' is './self.yaml', which makes a cycle: " +
                                 self + " -> " + self +
                                 "; expected a base that does "
                                 "not lead back to this file");
  const std::string a = writeFile(dir, "a.yaml", "extends: b.yaml\n");
  const std::string b = writeFile(dir, "b.yaml", "grid: {spacing: [1, 1, 1]}\nextends: a.yaml\n");
  EXPECT_EQ(loadError(a), b + ":2: key 'extends' is 'a.yaml', which makes a cycle: " + a + " -> " +
                              b + " -> " + dir +
                              "/a.yaml; expected a base that does not lead "
                              "back to this file");
  // Sixteen files that extend one another load; seventeen are refused.
  for (int i = 0; i < 17; ++i)
    writeFile(dir, "chain" + std::to_string(i) + ".yaml",
              "extends: chain" + std::to_string(i + 1) + ".yaml\n");
  writeFile(dir, "chain17.yaml", kBase);
  EXPECT_EQ(Config(Document::load(dir + "/chain1.yaml"), demoSchema()).integer("dem.threads"), 2);
  EXPECT_EQ(loadError(dir + "/chain0.yaml"),
            dir +
                "/chain16.yaml:1: key 'extends' is 'chain17.yaml': more than 16 files extend one "
                "another; expected a shorter chain");
  // Broken YAML in a base names the base and its line.
  writeFile(dir, "broken.yaml", "dem:\n  threads: [1,\n");
  const std::string onBroken = writeFile(dir, "on-broken.yaml", "extends: broken.yaml\n");
  const std::string broken = loadError(onBroken);
  EXPECT_EQ(broken.rfind(dir + "/broken.yaml:", 0), 0u) << broken;
  EXPECT_NE(broken.find("not valid YAML"), std::string::npos) << broken;
}

// The shipped variants are their bases plus the keys they name, nothing else.
TEST(ConfigExtends, TheFlumeVariantsAreTheirBasesWithTheirKeys) {
  const std::string root = std::string(ARMORFLOW_SOURCE_DIR) + "/configs/flume/";
  for (const std::string slope : {"1to1", "1to3"}) {
    const auto variant = Document::load(root + "flume-" + slope + "-yielding-toe.yaml");
    const auto base =
        Document::load(root + "flume-" + slope + ".yaml",
                       {"run.name=flume-" + slope + "-yielding-toe",
                        "dem.revetment.toe_wall_height=0", "dem.contact.wall.mu=0.7"});
    EXPECT_EQ(variant.dump(), base.dump()) << slope;
    // A key the variant leaves alone is placed in the base, on its line there.
    EXPECT_EQ(variant.where("dem.revetment.density"), base.where("dem.revetment.density"));
  }
}

// FNV-1a 64 (armorflow/common/Hash.hpp), the cache-key hash: the published test vectors
// (Fowler/Noll/Vo reference code: "" -> offset basis, "a", "foobar").
TEST(Hash, Fnv1a64MatchesTheReferenceVectors) {
  EXPECT_EQ(armorflow::fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(armorflow::fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(armorflow::fnv1a64("foobar"), 0x85944171f73967e8ULL);
}
