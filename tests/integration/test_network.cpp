// Runs across machines: the services are started on their own (as a user would on other hosts)
// and listen on distinct network addresses; the coupler connects to them with only the config
// changed. Here the hosts are distinct loopback addresses 127.0.0.2 and 127.0.0.3 (tcp).
#include <gtest/gtest.h>

#include "Process.hpp"

using namespace armorflow::testing;
using namespace std::chrono_literals;

namespace {
int port(int offset) { return 20000 + (::getpid() % 20000) + offset; }
}  // namespace

TEST(Network, ServicesOnDistinctAddressesOverTcp) {
  const std::string dir = tempDir("net");
  const std::string demEp = "tcp://127.0.0.2:" + std::to_string(port(0));
  const std::string cfdEp = "tcp://127.0.0.3:" + std::to_string(port(1));
  Proc dem = spawn({bin("dem_service"), "--listen", demEp}, dir + "/dem.out", dir + "/dem.err");
  Proc cfd = spawn({bin("cfd_service"), "--listen", cfdEp}, dir + "/cfd.out", dir + "/cfd.err");
  ASSERT_TRUE(waitFor(dir + "/dem.err", "listening on " + demEp, 10s)) << readFile(dir + "/dem.err");
  ASSERT_TRUE(waitFor(dir + "/cfd.err", "listening on " + cfdEp, 10s)) << readFile(dir + "/cfd.err");
  const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                      dir + "/run", "--set", "services.dem.launch=false", "--set",
                      "services.dem.endpoint=" + demEp, "--set", "services.cfd.launch=false",
                      "--set", "services.cfd.endpoint=" + cfdEp},
                     dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("connecting to dem_service at " + demEp), std::string::npos) << r.err;
  // The services end by themselves after the coupler's Shutdown.
  EXPECT_EQ(waitExit(dem, 10s).value_or(-1), 0) << readFile(dir + "/dem.err");
  EXPECT_EQ(waitExit(cfd, 10s).value_or(-1), 0) << readFile(dir + "/cfd.err");
  killGroup(dem);
  killGroup(cfd);
  EXPECT_EQ(h5py(dir + "/run/results.h5", "sorted(set(int(s) for s in f['series/stage'][:]))"),
            "[1, 2, 3, 4]");
}

TEST(Network, LaunchedServicesOnTcpLoopback) {
  const std::string dir = tempDir("net-launch");
  const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                      dir + "/run", "--set",
                      "services.dem.endpoint=tcp://127.0.0.1:" + std::to_string(port(2)), "--set",
                      "services.cfd.endpoint=tcp://127.0.0.1:" + std::to_string(port(3))},
                     dir);
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(Network, ServiceIsRefusedWhenTheWrongRoleAnswers) {
  // A DEM service at the CFD's endpoint: the hand-shake names the mismatch.
  const std::string dir = tempDir("net-role");
  const std::string ep = "tcp://127.0.0.2:" + std::to_string(port(4));
  Proc dem = spawn({bin("dem_service"), "--listen", ep}, dir + "/dem.out", dir + "/dem.err");
  ASSERT_TRUE(waitFor(dir + "/dem.err", "listening", 10s));
  const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                      dir + "/run", "--set", "services.cfd.launch=false", "--set",
                      "services.cfd.endpoint=" + ep},
                     dir, 60s);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("cfd_service at " + ep + " is a dem solver, expected a cfd solver"), std::string::npos) << r.err;
  killGroup(dem);
}
