// The run schema shared by readRunSettings() and `armorflow check` (built once, immutable), and
// readRunSettings() over it: the same settings and the same refusals on every call and thread.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

using namespace armorflow;
using namespace armorflow::coupling;

namespace {
std::string src(const std::string& rel) { return std::string(ARMORFLOW_SOURCE_DIR) + "/" + rel; }

config::Document tiny(const std::vector<std::string>& overrides = {}) {
  return config::Document::load(src("tests/integration/configs/tiny.yaml"), overrides);
}
}  // namespace

TEST(SharedRunSchema, IsTheSchemaRunSchemaBuildsForEachSolver) {
  for (const std::string solver : {"armorflow", "external"}) {
    const config::Schema& shared = sharedRunSchema(solver);
    EXPECT_EQ(&shared, &sharedRunSchema(solver)) << solver << ": built again on a second call";
    const config::Schema built = runSchema(solver);
    ASSERT_EQ(shared.keys().size(), built.keys().size()) << solver;
    EXPECT_EQ(shared.reference("keys"), built.reference("keys")) << solver;
  }
  EXPECT_NE(&sharedRunSchema("armorflow"), &sharedRunSchema("external"));
  // The external solver's 'cfd' section is opaque, ArmorFlow's is declared key by key.
  ASSERT_NE(sharedRunSchema("external").find("cfd"), nullptr);
  EXPECT_EQ(sharedRunSchema("external").find("cfd")->type, config::Type::Map);
  EXPECT_EQ(sharedRunSchema("armorflow").find("cfd"), nullptr);
  EXPECT_NE(sharedRunSchema("armorflow").find("cfd.boundary.xmin.type"), nullptr);
}

TEST(SharedRunSchema, AnUnknownSolverIsAProgrammingError) {
  try {
    (void)sharedRunSchema("openfoam");
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("'openfoam' is neither 'armorflow' nor 'external'"),
              std::string::npos)
        << e.what();
  }
}

TEST(ReadRunSettings, RefusalsAndValuesDoNotCarryOverFromCallToCall) {
  const RunSettings a = readRunSettings(tiny());
  // A refused document in between: the shared schema keeps no trace of it.
  try {
    (void)readRunSettings(tiny({"grid.countz=[1, 2, 3]", "fluid.density=-5"}));
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    const std::string m = e.what();
    EXPECT_NE(m.find("refused (2 problems)"), std::string::npos) << m;
    EXPECT_NE(m.find("--set grid.countz=[1, 2, 3]: unknown key 'grid.countz' (did you mean "
                     "'counts'?)"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("key 'fluid.density' = '-5': out of range"), std::string::npos) << m;
  }
  const RunSettings b = readRunSettings(tiny({"fluid.density=1025"}));
  const RunSettings c = readRunSettings(tiny());
  EXPECT_EQ(a.grid.counts, c.grid.counts);
  EXPECT_EQ(a.fluidDensity, c.fluidDensity);
  EXPECT_EQ(b.fluidDensity, 1025.0);
  EXPECT_EQ(a.plannedEndTime(), c.plannedEndTime());
  EXPECT_EQ(a.demYaml, c.demYaml);
  EXPECT_EQ(a.cfdYaml, c.cfdYaml);
}

TEST(ReadRunSettings, ThreadsReadingAtOnceGetWhatOneThreadGets) {
  // The first use of the shared schemas and the reads race here (a data race would show under
  // the sanitizer build, scripts/sanitize.sh; a wrong result anywhere).
  const std::vector<std::string> external = {"services.cfd.solver=external", "cfd={anything: 1}"};
  std::vector<double> ends(8, -1);
  std::vector<std::string> errors(8);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < ends.size(); ++t) {
    threads.emplace_back([&, t] {
      try {
        for (int i = 0; i < 20; ++i) {
          const RunSettings s = readRunSettings(t % 2 ? tiny(external) : tiny());
          if (i == 0) ends[t] = s.plannedEndTime();
          if (s.plannedEndTime() != ends[t]) errors[t] = "a different end time";
        }
      } catch (const std::exception& e) {
        errors[t] = e.what();
      }
    });
  }
  for (auto& th : threads) th.join();
  const double armorflowEnd = readRunSettings(tiny()).plannedEndTime();
  const double externalEnd = readRunSettings(tiny(external)).plannedEndTime();
  for (std::size_t t = 0; t < ends.size(); ++t) {
    EXPECT_EQ(errors[t], "") << "thread " << t;
    EXPECT_EQ(ends[t], t % 2 ? externalEnd : armorflowEnd) << "thread " << t;
  }
}

TEST(ReadRunSettings, FuzzedPrismCornerInHexIsReadNotThrownOut) {
  // The input the standalone fuzz driver found (fuzz_run_settings_standalone -seed=7, mutation
  // 18578): configs/default.yaml with a CFD prism corner written 0x10. Validation accepted it
  // and readRunSettings() then threw YAML::TypedBadConversion (not armorflow::Error), so
  // `armorflow check` died with an internal error.
  const auto doc = config::Document::load(
      src("configs/default.yaml"),
      {"cfd.obstacles.prisms=[{xMin: 0.0, xMax: 0.6, yz: [0.0, 0.0, 0.6, 0.0, 0.2, 0x10]}]"});
  const RunSettings s = readRunSettings(doc);
  EXPECT_NE(s.cfdYaml.find("0x10"), std::string::npos) << s.cfdYaml;
}

// The one-way load ramp (coupling.one_way.ramp): read, and refused before anything starts when it
// cannot run (longer than its stage, or the stage switched off), naming the file, key and values.
TEST(ReadRunSettings, OneWayLoadRampIsReadAndRefusedWhereItCannotRun) {
  EXPECT_EQ(readRunSettings(tiny()).oneWayRamp, 0.0);  // default: the loads at once
  EXPECT_EQ(readRunSettings(tiny({"coupling.one_way.ramp=0.015"})).oneWayRamp, 0.015);
  const auto refusal = [](const std::vector<std::string>& o) {
    try {
      (void)readRunSettings(tiny(o));
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::Config);
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  const std::string longer = refusal({"coupling.one_way.ramp=0.05"});  // the stage is 0.02 s
  EXPECT_NE(longer.find("tiny.yaml"), std::string::npos) << longer;
  EXPECT_NE(longer.find("key 'coupling.one_way.ramp' = 0.05 s: expected at most "
                        "coupling.one_way.duration = 0.02 s"),
            std::string::npos)
      << longer;
  const std::string off = refusal({"coupling.one_way.ramp=0.01", "coupling.one_way.enabled=false"});
  EXPECT_NE(off.find("key 'coupling.one_way.ramp' = 0.01 s: the load ramp runs in the one-way "
                     "stage, which coupling.one_way.enabled = false switches off"),
            std::string::npos)
      << off;
}
