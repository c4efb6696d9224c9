// Checkpoint and resume (docs/checkpoint.md) with the real executables on loopback:
//  * a run killed (SIGKILL, after output written past its last checkpoint), resumed, killed again
//    (latest checkpoint in a one-way stage) and resumed again equals the uninterrupted run: DEM states bit for bit, CFD fields to 1e-12 relative (here: identical),
//    every per-step series, the probes and every snapshot; the output after the checkpoint was
//    truncated, not duplicated; only the newest `checkpoint.keep` checkpoints remain;
//  * a resume without a checkpoint, or with a changed config.yaml, is refused with its reason;
//  * a NaN in exchanged data (test hook ARMORFLOW_INJECT_NAN) ends the run in that coupling step
//    with exit code 6 naming the array, the particle or cell and the time; the last checkpoint
//    still loads and the resumed run ends like an uninterrupted one.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <regex>

#include "Process.hpp"

using namespace armorflow::testing;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> tinyRun(const std::string& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"),
                                "--out", out, "--set", "output.interval=0.02"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// Runs with one environment variable set for the child processes.
Result runWithEnv(const std::vector<std::string>& argv, const std::string& dir, const char* name,
                  const std::string& value) {
  ::setenv(name, value.c_str(), 1);
  auto r = run(argv, dir, 120s);
  ::unsetenv(name);
  return r;
}

// Runs a Python script (with /usr/bin/python3: h5py, numpy) and returns what it prints.
std::string python(const std::string& dir, const std::string& script) {
  const std::string file = dir + "/check.py";
  std::ofstream(file) << script;
  std::string out;
  FILE* pipe = ::popen(("/usr/bin/python3 " + file + " 2>&1").c_str(), "r");
  if (!pipe) return "popen failed";
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  ::pclose(pipe);
  while (!out.empty() && out.back() == '\n') out.pop_back();
  return out;
}

// Compares two run directories; prints "same" or what differs. DEM arrays and every series but
// the wall times must be identical; CFD arrays within 1e-12 relative to the field's largest value.
std::string compareRuns(const std::string& dir, const std::string& a, const std::string& b) {
  return python(dir, R"(
import h5py, numpy as np
a, b = h5py.File(')" + a +
                         R"(/results.h5', 'r'), h5py.File(')" + b + R"(/results.h5', 'r')
bad = []
for k in a['series']:
    x, y = a['series'][k][:], b['series'][k][:]
    if k == 'wall_time':
        if not np.all(np.diff(y) >= 0): bad.append('wall_time not monotonic')
    elif k.endswith('_wall_time'):  # per-step timings: only their rows must match
        if x.shape != y.shape or not np.all(np.isfinite(y) & (y >= 0)): bad.append('series/%s %s %s' % (k, x.shape, y.shape))
    elif x.shape != y.shape or not np.array_equal(x, y, equal_nan=True): bad.append('series/%s %s %s' % (k, x.shape, y.shape))
if not np.all(np.diff(b['series/time'][:]) > 0): bad.append('series/time not increasing')
for k in ['time', 'velocity', 'pressure']:
    if not np.array_equal(a['probes'][k][:], b['probes'][k][:]): bad.append('probes/' + k)
sa, sb = sorted(a['snapshots']), sorted(b['snapshots'])
if sa != sb: bad.append('snapshots %d vs %d' % (len(sa), len(sb)))
for s in sa:
    if s not in b['snapshots']: continue
    ga, gb = a['snapshots'][s], b['snapshots'][s]
    if ga.attrs['time'][0] != gb.attrs['time'][0]: bad.append(s + ' time')
    for n in ga['dem']:
        if not np.array_equal(ga['dem'][n][()], gb['dem'][n][()]): bad.append(s + '/dem/' + n)
    for n in ga['cfd']:
        x, y = ga['cfd'][n][()], gb['cfd'][n][()]
        if np.max(np.abs(x - y)) > 1e-12 * max(np.max(np.abs(x)), 1e-300): bad.append(s + '/cfd/' + n)
print('same (%d steps, %d snapshots)' % (len(a['series/time']), len(sa)) if not bad else 'differ: ' + ', '.join(bad[:10]))
)");
}

std::string value(const std::string& statusText, const std::string& key) {
  std::smatch m;
  if (std::regex_search(statusText, m, std::regex(key + ": ([^\n]*)"))) return m[1];
  return "";
}

// The step numbers of the checkpoints the manifest names, oldest first.
std::vector<int> manifestSteps(const std::string& runDir) {
  const std::string text = readFile(runDir + "/checkpoints/manifest.yaml");
  std::vector<int> steps;
  const std::regex re("\n    step: ([0-9]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    steps.push_back(std::stoi((*it)[1]));
  return steps;
}

}  // namespace

TEST(Checkpoint, KilledAndResumedRunEqualsTheUninterruptedOne) {
  const std::string dir = tempDir("ckpt-resume");
  const auto ref = run(tinyRun(dir + "/ref"), dir, 120s);
  ASSERT_EQ(ref.code, 0) << ref.err;

  // Checkpoints every 0.03 s, the newest two kept; the coupler dies (SIGKILL) at the start of
  // coupling step 36, in the first two-way stage (steps 25-56), after output written past the
  // last checkpoint.
  const std::string run1 = dir + "/run";
  const auto killed = runWithEnv(tinyRun(run1, {"--set", "checkpoint.interval=0.03", "--set", "checkpoint.keep=2"}),
                                 dir, "ARMORFLOW_TEST_KILL_AT_STEP", "36");
  ASSERT_EQ(killed.code, 128 + SIGKILL) << killed.err;
  const std::string status = readFile(run1 + "/status.txt");
  EXPECT_EQ(value(status, "state"), "running") << status;
  const auto steps = manifestSteps(run1);
  ASSERT_EQ(steps.size(), 2u) << readFile(run1 + "/checkpoints/manifest.yaml");
  EXPECT_LT(steps.back(), 36);
  EXPECT_GT(std::stoi(value(status, "series_rows")), steps.back())
      << "the kill must come after output written past the checkpoint (to be truncated)";
  int dirs = 0;
  for (const auto& e : fs::directory_iterator(run1 + "/checkpoints")) dirs += e.is_directory();
  EXPECT_EQ(dirs, 2) << "only the checkpoints the manifest names are on disk";

  // Resumed, and killed again at step 70: its latest checkpoint is then one of the pre-flow of
  // the second flow step (steps 63-80; the CFD gets the held bed again for its drag); resumed
  // and killed at step 88: its latest checkpoint is one of the one-way stage (steps 81-86; the
  // DEM holds the frozen flow field).
  const auto again = runWithEnv({bin("armorflow"), "resume", run1}, dir, "ARMORFLOW_TEST_KILL_AT_STEP", "70");
  ASSERT_EQ(again.code, 128 + SIGKILL) << again.err;
  char id[32];
  std::snprintf(id, sizeof id, "step-%09d", steps.back());
  EXPECT_NE(again.err.find(std::string("resuming from checkpoint ") + id), std::string::npos) << again.err;
  const std::regex resumedFrom("resuming from checkpoint step-0*([0-9]+) at t = [^(]*\\(coupling step [0-9]+, ([a-z-]+)\\)");
  std::smatch m;
  const auto again2 = runWithEnv({bin("armorflow"), "resume", run1}, dir, "ARMORFLOW_TEST_KILL_AT_STEP", "88");
  ASSERT_EQ(again2.code, 128 + SIGKILL) << again2.err;
  ASSERT_TRUE(std::regex_search(again2.err, m, resumedFrom)) << again2.err;
  EXPECT_LT(std::stoi(m[1]), 70);
  EXPECT_EQ(m[2], "pre-flow") << again2.err;
  const auto resumed = run({bin("armorflow"), "resume", run1}, dir, 120s);
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  ASSERT_TRUE(std::regex_search(resumed.err, m, resumedFrom)) << resumed.err;
  EXPECT_LT(std::stoi(m[1]), 88);
  EXPECT_EQ(m[2], "one-way") << resumed.err;
  EXPECT_NE(resumed.out.find("run complete"), std::string::npos);
  EXPECT_EQ(compareRuns(dir, dir + "/ref", run1).substr(0, 4), "same") << compareRuns(dir, dir + "/ref", run1);
  EXPECT_EQ(value(readFile(run1 + "/status.txt"), "exit_code"), "0");
  // The interrupted run's service logs are kept beside the new ones.
  EXPECT_TRUE(fs::exists(run1 + "/logs/dem_service.1.log"));
  EXPECT_TRUE(fs::exists(run1 + "/logs/dem_service.log"));
  for (const auto& e : fs::recursive_directory_iterator(run1))
    EXPECT_NE(e.path().extension(), ".part") << e.path() << " left behind";

  // A changed config.yaml is refused before anything starts.
  {
    std::string cfg = readFile(run1 + "/config.yaml");
    const auto at = cfg.find("duration: 0.1");
    ASSERT_NE(at, std::string::npos) << cfg;
    cfg.replace(at, 13, "duration: 0.2");
    std::ofstream(run1 + "/config.yaml") << cfg;
    const auto r = run({bin("armorflow"), "resume", run1}, dir, 60s);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("config.yaml: the configuration differs from the one checkpoint step-"), std::string::npos) << r.err;
  }
}

// The flume campaigns run the parallel scheme, whose two-way steps carry the forces of the step
// before and send one solver's next request ahead of time. Killed at the start of coupling step
// 114 (the second two-way stage, steps 87-118), right after the checkpoint of step 113, and
// resumed, the run equals the uninterrupted one; and its counts of requests sent ahead (status.txt)
// are those of the whole run, as the uninterrupted run's: one per two-way step that may go ahead
// (54 here), whichever solver replied first, and at most 5 of them after the checkpoint.
TEST(Checkpoint, KilledAndResumedParallelRunEqualsTheUninterruptedOne) {
  const std::string dir = tempDir("ckpt-parallel");
  const std::vector<std::string> sets{"--set", "coupling.scheme=parallel",
                                      "--set", "output.interval=0.03",
                                      "--set", "checkpoint.interval=0.03"};
  const auto ref = run(tinyRun(dir + "/ref", sets), dir, 120s);
  ASSERT_EQ(ref.code, 0) << ref.err;
  const std::string run1 = dir + "/run";
  const auto killed = runWithEnv(tinyRun(run1, sets), dir, "ARMORFLOW_TEST_KILL_AT_STEP", "114");
  ASSERT_EQ(killed.code, 128 + SIGKILL) << killed.err;
  ASSERT_EQ(manifestSteps(run1).back(), 113) << readFile(run1 + "/checkpoints/manifest.yaml");
  const auto resumed = run({bin("armorflow"), "resume", run1}, dir, 120s);
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("resuming from checkpoint step-000000113"), std::string::npos)
      << resumed.err;
  EXPECT_EQ(compareRuns(dir, dir + "/ref", run1).substr(0, 4), "same")
      << compareRuns(dir, dir + "/ref", run1);
  const auto ahead = [](const std::string& status) {
    return std::stoi(value(status, "dem_requests_sent_ahead")) +
           std::stoi(value(status, "cfd_requests_sent_ahead"));
  };
  const std::string refStatus = readFile(dir + "/ref/status.txt");
  const std::string runStatus = readFile(run1 + "/status.txt");
  EXPECT_GT(ahead(refStatus), 40) << refStatus;
  EXPECT_EQ(ahead(runStatus), ahead(refStatus)) << runStatus;
}

TEST(Checkpoint, ResumeWithoutACheckpointIsRefusedNamingTheManifest) {
  const std::string dir = tempDir("ckpt-none");
  fs::copy_file(src("tests/integration/configs/tiny.yaml"), dir + "/config.yaml");
  const auto r = run({bin("armorflow"), "resume", dir}, dir, 60s);
  EXPECT_EQ(r.code, 7) << r.err;
  EXPECT_NE(r.err.find("no complete checkpoint in " + dir + "/checkpoints (" + dir +
                       "/checkpoints/manifest.yaml does not exist)"),
            std::string::npos)
      << r.err;
  const auto bad = run({bin("armorflow"), "resume", dir + "/nowhere"}, dir, 60s);
  EXPECT_EQ(bad.code, 1) << bad.err;
  EXPECT_NE(bad.err.find("nowhere"), std::string::npos) << bad.err;
  // A new run into a directory with an earlier run's checkpoints removes them (they would not
  // match its results.h5), saying so.
  fs::create_directories(dir + "/again/checkpoints/step-000000007");
  std::ofstream(dir + "/again/checkpoints/manifest.yaml") << "format: armorflow-checkpoints\n";
  const auto fresh = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out", dir + "/again",
                          "--set", "flow.steps=[{velocity: 0.3, duration: 0.01}]", "--set", "coupling.preflow.max_time=0.02"},
                         dir, 60s);
  EXPECT_EQ(fresh.code, 0) << fresh.err;
  EXPECT_NE(fresh.err.find("removing the checkpoints of an earlier run in " + dir + "/again/checkpoints"),
            std::string::npos) << fresh.err;
  EXPECT_FALSE(fs::exists(dir + "/again/checkpoints"));
}

TEST(NumericalFailure, NanInTheDemStateStopsTheRunInThatStepAndTheCheckpointStillLoads) {
  const std::string dir = tempDir("ckpt-nan");
  const auto ref = run(tinyRun(dir + "/ref"), dir, 120s);
  ASSERT_EQ(ref.code, 0) << ref.err;
  // A NaN in the x velocity of the third particle of the first DEM state sent at t >= 0.33 s
  // (first two-way stage, t = 0.322-0.422 s), with checkpoints every 0.05 s.
  const std::string runDir = dir + "/run";
  const double injectAt = 0.33;
  const auto r = runWithEnv(tinyRun(runDir, {"--set", "checkpoint.interval=0.05"}), dir,
                            "ARMORFLOW_INJECT_NAN", "particle_velocity:2:0.33");
  ASSERT_EQ(r.code, 6) << r.err;
  const std::string id = h5py(dir + "/ref/results.h5", "int(f['snapshots/000000/dem/id'][2])");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      r.err, m,
      std::regex("non-finite value nan in 'particle_velocity' from dem_service \\([^)]*\\) at particle id " + id +
                 ", simulated time t = ([0-9.e+-]+) s \\(coupling step ([0-9]+), two-way stage\\)")))
      << r.err;
  const double t = std::stod(m[1]);
  const int step = std::stoi(m[2]);
  const double interval = std::stod(h5py(dir + "/ref/results.h5", "float(np.diff(f['series/time'][:])[f['series/stage'][1:] == 3].max())"));
  EXPECT_GE(t, injectAt - 1e-12);
  EXPECT_LT(t, injectAt + interval + 1e-9) << "stopped in the coupling step that carried the NaN";
  // Everything before that step is on disk, nothing of it or after it.
  const std::string h5 = runDir + "/results.h5";
  EXPECT_EQ(h5py(h5, "int(f['series/step'][-1])"), std::to_string(step - 1));
  EXPECT_EQ(h5py(h5, "bool(f['series/time'][-1] < " + std::to_string(injectAt) + ")"), "True");
  const std::string status = readFile(runDir + "/status.txt");
  EXPECT_EQ(value(status, "exit_code"), "6");
  EXPECT_EQ(value(status, "coupling_steps"), std::to_string(step));
  // The message points at the last checkpoint, which is intact and from before the NaN.
  EXPECT_NE(r.err.find("the last complete checkpoint is step-"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'armorflow resume " + runDir + "' continues from it"), std::string::npos) << r.err;
  const auto steps = manifestSteps(runDir);
  ASSERT_FALSE(steps.empty());
  EXPECT_LT(steps.back(), step);
  const auto resumed = run({bin("armorflow"), "resume", runDir}, dir, 120s);
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(compareRuns(dir, dir + "/ref", runDir).substr(0, 4), "same") << compareRuns(dir, dir + "/ref", runDir);
}

// Nothing reads the DEM's state (porosity and particles, 0.7 MB on the flume grid) during the
// held stages, so the coupler asks for it only in their last step (Advance.want_state). A NaN
// injected into the first DEM state sent at t >= 0.305 s, within the one-way stage (steps 19-24,
// t = 0.303-0.322 s), therefore arrives with the stage's last step, not the one after 0.305 s.
TEST(NumericalFailure, HeldStagesSendTheDemStateOnlyInTheirLastStep) {
  const std::string dir = tempDir("held-state");
  const auto ref = run(tinyRun(dir + "/ref"), dir, 120s);
  ASSERT_EQ(ref.code, 0) << ref.err;
  const std::string h5 = dir + "/ref/results.h5";
  // The first flow step's one-way stage (the second flow step's starts after t = 0.7 s).
  const std::string oneWay = "(f['series/stage'][:] == 2) & (f['series/time'][:] < 0.5)";
  const double first = std::stod(h5py(h5, "repr(float(f['series/time'][:][" + oneWay + "][0]))"));
  const double last = std::stod(h5py(h5, "repr(float(f['series/time'][:][" + oneWay + "][-1]))"));
  const int lastStep = std::stoi(h5py(h5, "int(f['series/step'][:][" + oneWay + "][-1])"));
  const double injectAt = 0.305;
  ASSERT_LT(first, injectAt);
  ASSERT_LT(injectAt + 0.005, last) << "the injection must fall before the stage's last step";
  const auto r = runWithEnv(tinyRun(dir + "/run"), dir, "ARMORFLOW_INJECT_NAN",
                            "particle_velocity:1:" + std::to_string(injectAt));
  ASSERT_EQ(r.code, 6) << r.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      r.err, m,
      std::regex("non-finite value nan in 'particle_velocity' from dem_service \\([^)]*\\) at "
                 "particle id [0-9]+, simulated time t = ([0-9.e+-]+) s \\(coupling step "
                 "([0-9]+), one-way stage\\)")))
      << r.err;
  EXPECT_NEAR(std::stod(m[1]), last, 1e-6);  // the message has six digits
  EXPECT_EQ(std::stoi(m[2]), lastStep);
}

TEST(NumericalFailure, NanInThePorosityNamesTheCell) {
  const std::string dir = tempDir("ckpt-nan-cell");
  // Cell 37 of the 8 x 4 x 4 grid is (i, j, k) = (5, 0, 1).
  const auto r = runWithEnv(tinyRun(dir + "/run"), dir, "ARMORFLOW_INJECT_NAN", "porosity:37:0.3");
  ASSERT_EQ(r.code, 6) << r.err;
  EXPECT_NE(r.err.find("non-finite value nan in 'porosity' from dem_service"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("at cell (5, 0, 1), simulated time t = 0.3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no checkpoint was written"), std::string::npos) << r.err;
  // A malformed hook is refused, naming the variable and the expected form.
  const auto bad = runWithEnv(tinyRun(dir + "/bad"), dir, "ARMORFLOW_INJECT_NAN", "porosity:x");
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("ARMORFLOW_INJECT_NAN='porosity:x': expected FIELD:INDEX:TIME"), std::string::npos) << bad.err;
}
