// Faults of the process group: each ends the run cleanly, with the right exit code and message,
// within a bounded detection time, with no process of the group left and the results readable.
// Exit codes: 3 peer/protocol, 4 child failed, 5 timeout, 130 interrupted (README "Exit codes").
#include <gtest/gtest.h>

#include "Process.hpp"

using namespace armorflow::testing;
using namespace std::chrono_literals;

namespace {
// A tiny run made long enough (many two-way steps) to inject a fault in its middle.
std::vector<std::string> longRun(const std::string& dir, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"),
                                "--out", dir + "/run",
                                "--set", "flow.steps=[{velocity: 0.3, duration: 20.0}]",
                                "--set", "coupling.heartbeat_timeout=2",
                                "--set", "output.interval=0.02"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

struct Injected {
  int code = -1;
  double detectSeconds = 0;
  std::string err;
  pid_t dem = -1, cfd = -1;
};

// Starts a long run, waits for two-way coupling, applies `fault` to the named child.
Injected inject(const std::string& tag, const std::string& victim, int sig) {
  const std::string dir = tempDir(tag);
  Proc p = spawn(longRun(dir), dir + "/stdout.txt", dir + "/stderr.txt");
  Injected r;
  EXPECT_TRUE(waitFor(dir + "/stdout.txt", "[two-way ]", 60s)) << readFile(dir + "/stderr.txt");
  const std::string log = readFile(dir + "/stderr.txt");
  r.dem = childPid(log, "dem_service");
  r.cfd = childPid(log, "cfd_service");
  const pid_t target = victim == "dem_service" ? r.dem : victim == "cfd_service" ? r.cfd : p.pid;
  EXPECT_GT(target, 0);
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(target, sig);
  auto code = waitExit(p, 30s);
  r.detectSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!code) {
    killGroup(p);
    ADD_FAILURE() << "the coupler did not exit within 30 s after the fault";
  }
  r.code = code.value_or(-1);
  r.err = readFile(dir + "/stderr.txt");
  // Everything written so far stays readable.
  EXPECT_EQ(h5py(dir + "/run/results.h5", "len(f['series/time']) > 0"), "True") << tag;
  // No process of the group is left (a SIGSTOPped child included).
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (!gone({r.dem, r.cfd}) && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
  EXPECT_TRUE(gone({r.dem, r.cfd})) << tag;
  return r;
}

Injected badPeer(const std::string& mode, std::vector<std::string> extra = {}) {
  const std::string dir = tempDir("peer-" + mode);
  std::vector<std::string> a = {bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"),
                                "--out", dir + "/run", "--set", "services.cfd.solver=external",
                                "--set", "cfd={}",
                                "--set", "services.cfd.program=" + bin("fake_service") + " --mode " + mode,
                                "--set", "coupling.startup_timeout=2"};
  a.insert(a.end(), extra.begin(), extra.end());
  const auto t0 = std::chrono::steady_clock::now();
  const auto res = run(a, dir, 30s);
  Injected r;
  r.code = res.code;
  r.err = res.err;
  r.detectSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.dem = childPid(res.err, "dem_service");
  r.cfd = childPid(res.err, "cfd_service");
  EXPECT_TRUE(gone({r.dem, r.cfd})) << mode;
  return r;
}
}  // namespace

TEST(Faults, KillNineOfTheDemIsNamedWithItsSignal) {
  const auto r = inject("kill-dem", "dem_service", SIGKILL);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("dem_service (pid " + std::to_string(r.dem) + ") was killed by signal 9"), std::string::npos) << r.err;
  EXPECT_LT(r.detectSeconds, 3.0);
}

TEST(Faults, KillNineOfTheCfdIsNamedWithItsSignal) {
  const auto r = inject("kill-cfd", "cfd_service", SIGKILL);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("cfd_service (pid " + std::to_string(r.cfd) + ") was killed by signal 9"), std::string::npos) << r.err;
  EXPECT_LT(r.detectSeconds, 3.0);
}

TEST(Faults, StoppedChildIsDetectedByTheHeartbeatTimeout) {
  const auto r = inject("stop-cfd", "cfd_service", SIGSTOP);
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_NE(r.err.find("cfd_service"), std::string::npos);
  EXPECT_NE(r.err.find("it hangs or is stopped"), std::string::npos) << r.err;
  // heartbeat_timeout = 2 s: detected after 2 s, within one more second.
  EXPECT_GT(r.detectSeconds, 1.5);
  EXPECT_LT(r.detectSeconds, 4.5);
}

TEST(Faults, SigtermOfTheCouplerStopsEveryChild) {
  const auto r = inject("term-coupler", "coupler", SIGTERM);
  EXPECT_EQ(r.code, 130) << r.err;
  EXPECT_NE(r.err.find("interrupted"), std::string::npos) << r.err;
  EXPECT_LT(r.detectSeconds, 5.0);
}

TEST(Faults, GarbageBytesAreAMalformedMessage) {
  const auto r = badPeer("garbage");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("malformed message from cfd_service"), std::string::npos) << r.err;
  EXPECT_LT(r.detectSeconds, 10.0);
}

TEST(Faults, OversizedFrameIsRefusedAndTheConnectionDropped) {
  const auto r = badPeer("oversized", {"--set", "coupling.max_message_bytes=1000000"});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("larger than the limit of 1000000 bytes"), std::string::npos) << r.err;
  EXPECT_LT(r.detectSeconds, 10.0);
}

TEST(Faults, VersionMismatchIsRefusedAtHandshakeNamingBothVersions) {
  const auto r = badPeer("version");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("speaks version 2, this program speaks version 1"), std::string::npos) << r.err;
}

TEST(Faults, OutOfOrderReplyNamesExpectedAndReceived) {
  const auto r = badPeer("order");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("expected HelloReply, received SetupReply"), std::string::npos) << r.err;
}

TEST(Faults, SilentPeerTimesOutAtStartup) {
  const auto r = badPeer("silent");
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_NE(r.err.find("sent nothing"), std::string::npos) << r.err;
  EXPECT_LT(r.detectSeconds, 8.0);
}

// A service that exits with an error code after a run it completed (a crash while it ends, or a
// sanitizer report when it exits: scripts/sanitize.sh) fails the run: exit code 4, naming it.
TEST(Faults, ServiceExitingWithAnErrorAfterTheRunFailsIt) {
  const std::string dir = tempDir("exit-after-run");
  {
    std::ofstream wrap(dir + "/wrap.sh");
    wrap << "\"$@\"\nexit 3\n";  // runs the real service, then fails
  }
  const auto res = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                        dir + "/run", "--set",
                        "services.dem.program=/bin/sh " + dir + "/wrap.sh " + bin("dem_service")},
                       dir, 120s);
  EXPECT_EQ(res.code, 4) << res.err;
  const pid_t dem = childPid(res.err, "dem_service");
  EXPECT_NE(res.err.find("dem_service (pid " + std::to_string(dem) + ") exited with code 3 after the run; its log: " +
                         dir + "/run/logs/dem_service.log"),
            std::string::npos)
      << res.err;
  // The run itself went to its end, and results.h5 holds every output that status.txt counts.
  EXPECT_NE(readFile(dir + "/run/logs/dem_service.log").find("shutdown: run complete"), std::string::npos);
  std::smatch m;
  const std::string status = readFile(dir + "/run/status.txt");
  ASSERT_TRUE(std::regex_search(status, m, std::regex("output_snapshots: ([0-9]+)"))) << status;
  EXPECT_GT(std::stoi(m[1]), 2) << status;
  EXPECT_EQ(h5py(dir + "/run/results.h5", "len(f['snapshots'])"), m[1].str()) << status;
}
