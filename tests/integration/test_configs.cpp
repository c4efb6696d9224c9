// Bad configurations are refused before anything starts: `armorflow check` and `armorflow run`
// exit with code 2 and a message naming the place (file:line or the --set), the key, the value
// and what was expected; `run` launches no process and creates no run directory.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "Process.hpp"

using namespace armorflow::testing;

namespace {
struct BadCase {
  std::string set;                     // the --set that breaks tiny.yaml
  std::vector<std::string> expected;   // fragments of the message
};

const std::vector<BadCase>& cases() {
  static const std::vector<BadCase> c = {
      {"grid.spacing=[0, 0.05, 0.05]", {"grid.spacing", "out of range", "(m)"}},
      {"grid.counts=[8, 4]", {"grid.counts", "wrong length", "3..3 numbers"}},
      {"grid.counts=[8.5, 4, 4]", {"grid.counts", "integers"}},
      {"fluid.density=-1", {"fluid.density", "'-1'", "[1, 20000] (kg/m^3)"}},
      {"flow.steps=[]", {"flow.steps", "1..1000 items"}},
      {"flow.steps=[{velocity: 1.0}]", {"flow.steps[0].duration", "is required"}},
      {"dem.contact.stone.kn=-5", {"dem.contact.stone.kn", "'-5'", "(N/m)"}},
      {"dem.contact.model=hertz", {"dem.contact.model", "'hertz'", "one of: linear"}},
      {"dem.scenario=sand", {"dem.scenario", "one of: particles"}},
      {"cfd.boundary.xmin.type=inflow", {"cfd.boundary.xmin.type", "'inflow'", "one of: wall, inlet"}},
      {"coupling.scheme=jacobi", {"coupling.scheme", "one of: staggered, parallel"}},
      {"services.dem.endpoint=tcp://host", {"services.dem.endpoint", "tcp://HOST:PORT"}},
      {"services.cfd.endpoint=tcp://127.0.0.1:70000", {"services.cfd.endpoint", "[1, 65535]"}},
      {"services.dem.launch=false", {"services.dem.endpoint", "needs its endpoint"}},
      {"coupling.intervall=0.1", {"unknown key 'coupling.intervall'", "did you mean 'interval'"}},
      {"cfd.gravity=[0, 0, -9.81]", {"cfd.gravity", "set once for the whole run"}},
      {"coupling.heartbeat_interval=4", {"coupling.heartbeat_interval", "at most half"}},
      {"coupling.preflow.min_time=5", {"coupling.preflow.min_time", "at most coupling.preflow.max_time"}},
      {"dem.porosity.method=voxel", {"dem.porosity.method", "one of: centre, exact, volume"}},
      {"coupling.forces.drag.law=stokes2", {"coupling.forces.drag.law", "stokes2"}},
      {"output.interval=abc", {"output.interval", "not a number"}},
      {"services.cfd.solver=openfoam", {"services.cfd.solver", "one of: armorflow, external"}},
      {"cfd.probes=[{name: p, position: [1, 2]}]", {"cfd.probes[0].position", "3 numbers"}},
      {"coupling.forces.turbulent_dispersion={enabled: true, admittance: vickery}",
       {"coupling.forces.turbulent_dispersion.admittance", "'vickery'", "cfd.turbulence.model = 'laminar'",
        "expected k-epsilon"}},
  };
  return c;
}
}  // namespace

class BadConfig : public ::testing::TestWithParam<std::size_t> {};

TEST_P(BadConfig, IsRefusedBeforeAnyLaunchWithTheRightMessage) {
  const BadCase& c = cases()[GetParam()];
  const std::string dir = tempDir("badcfg-" + std::to_string(GetParam()));
  const std::string config = src("tests/integration/configs/tiny.yaml");
  const auto check = run({bin("armorflow"), "check", config, "--set", c.set}, dir);
  EXPECT_EQ(check.code, 2) << c.set << "\n" << check.err;
  for (const auto& frag : c.expected)
    EXPECT_NE(check.err.find(frag), std::string::npos) << "missing '" << frag << "' in:\n" << check.err;
  EXPECT_NE(check.err.find("tiny.yaml"), std::string::npos) << check.err;  // names the file
  const auto r = run({bin("armorflow"), "run", config, "--out", dir + "/run", "--set", c.set}, dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err.find("(pid "), std::string::npos) << "a process was started:\n" << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/run")) << "the run directory was created";
}

INSTANTIATE_TEST_SUITE_P(AllCases, BadConfig, ::testing::Range<std::size_t>(0, 24));

TEST(BadConfigFile, NamesTheLineOfTheBadValue) {
  const std::string dir = tempDir("badline");
  std::string text = readFile(src("tests/integration/configs/tiny.yaml"));
  const auto pos = text.find("counts: [8, 4, 4]");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 17, "counts: [8, 4, -4]");
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  const std::string file = dir + "/bad.yaml";
  std::ofstream(file) << text;
  const auto r = run({bin("armorflow"), "check", file}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(file + ":" + std::to_string(line) + ": key 'grid.counts' = '[8, 4, -4]'"),
            std::string::npos) << r.err;
}

TEST(BadConfigFile, MissingFileAndBrokenYamlAreConfigErrors) {
  const std::string dir = tempDir("badfile");
  auto r = run({bin("armorflow"), "check", dir + "/nope.yaml"}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cannot be opened"), std::string::npos) << r.err;
  std::ofstream(dir + "/broken.yaml") << "grid:\n  counts: [1, 2\n";
  r = run({bin("armorflow"), "check", dir + "/broken.yaml"}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not valid YAML"), std::string::npos) << r.err;
  r = run({bin("armorflow"), "check", src("tests/integration/configs/tiny.yaml"), "--set", "novalue"}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("expected key=value"), std::string::npos) << r.err;
  r = run({bin("armorflow"), "frobnicate"}, dir);
  EXPECT_EQ(r.code, 1) << "a usage error has its own exit code";
}

TEST(GoodConfig, EveryShippedConfigValidates) {
  // configs/default.yaml, the flume configs and their variants (which extend them).
  const std::string dir = tempDir("goodcfg");
  std::vector<std::string> configs;
  for (const auto& e : std::filesystem::recursive_directory_iterator(src("configs")))
    if (e.is_regular_file() && e.path().extension() == ".yaml")
      configs.push_back(e.path().string());
  std::sort(configs.begin(), configs.end());
  ASSERT_GE(configs.size(), 5u) << "default, flume-1to1, flume-1to3 and their two variants";
  for (const auto& c : configs) {
    const auto r = run({bin("armorflow"), "check", c}, dir);
    EXPECT_EQ(r.code, 0) << c << ": " << r.err;
    EXPECT_NE(r.out.find("valid"), std::string::npos) << c << ": " << r.out;
  }
}

TEST(Documentation, ConfigurationReferenceIsCurrent) {
  // docs/configuration.md is `armorflow schema` plus a short header: regenerate it when keys change.
  const std::string dir = tempDir("schema");
  const auto r = run({bin("armorflow"), "schema"}, dir);
  ASSERT_EQ(r.code, 0);
  const std::string doc = readFile(src("docs/configuration.md"));
  const auto start = doc.find("## Configuration keys");
  ASSERT_NE(start, std::string::npos);
  EXPECT_EQ(doc.substr(start), r.out) << "docs/configuration.md is out of date: run\n"
                                         "  build/bin/armorflow schema and replace the table";
}
