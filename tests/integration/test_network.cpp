// Runs across machines: the services are started on their own (as a user would on other hosts)
// and listen on distinct network addresses; the coupler connects to them with only the config
// changed. Two variants: two network namespaces joined by a veth pair (needs root and iproute2;
// the test prints which variant ran), and distinct loopback addresses 127.0.0.2 / 127.0.0.3.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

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

TEST(Network, ServicesInTwoNetworkNamespacesJoinedByVeth) {
  // Namespace A holds the coupler and the DEM (address .1), namespace B the CFD (address .2):
  // every CFD message crosses the veth pair.
  const std::string tag = std::to_string(::getpid() % 100000);
  const std::string net = "10.231." + std::to_string(::getpid() % 250 + 1);
  const std::string script = src("tests/integration/netns.sh");
  const bool haveNetns = std::system((script + " up " + tag + " " + net + " 2>/dev/null").c_str()) == 0;
  const std::string a = "af-a-" + tag, b = "af-b-" + tag;
  std::vector<std::string> inA, inB;
  std::string demHost = "127.0.0.2", cfdHost = "127.0.0.3";
  if (haveNetns) {
    inA = {"/usr/sbin/ip", "netns", "exec", a};
    inB = {"/usr/sbin/ip", "netns", "exec", b};
    if (!std::filesystem::exists(inA[0])) inA[0] = inB[0] = "/sbin/ip";
    demHost = net + ".1";
    cfdHost = net + ".2";
    std::printf("variant: two network namespaces %s (%s) and %s (%s) joined by a veth pair\n",
                a.c_str(), demHost.c_str(), b.c_str(), cfdHost.c_str());
    std::fflush(stdout);
  } else {
    std::printf("variant: network namespaces unavailable here; distinct loopback addresses\n");
    std::fflush(stdout);
  }
  auto with = [](std::vector<std::string> prefix, const std::vector<std::string>& cmd) {
    prefix.insert(prefix.end(), cmd.begin(), cmd.end());
    return prefix;
  };
  const std::string dir = tempDir("netns");
  const std::string demEp = "tcp://" + demHost + ":" + std::to_string(port(5));
  const std::string cfdEp = "tcp://" + cfdHost + ":" + std::to_string(port(6));
  // Plain on purpose (this test is about the transport; test_security.cpp runs it with CURVE):
  // non-loopback endpoints need the explicit opt-out on both sides.
  Proc dem = spawn(with(inA, {bin("dem_service"), "--listen", demEp, "--allow-plain-remote"}), dir + "/dem.out", dir + "/dem.err");
  Proc cfd = spawn(with(inB, {bin("cfd_service"), "--listen", cfdEp, "--allow-plain-remote"}), dir + "/cfd.out", dir + "/cfd.err");
  EXPECT_TRUE(waitFor(dir + "/dem.err", "listening on " + demEp, 10s)) << readFile(dir + "/dem.err");
  EXPECT_TRUE(waitFor(dir + "/cfd.err", "listening on " + cfdEp, 10s)) << readFile(dir + "/cfd.err");
  const auto r = run(with(inA, {bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"),
                                "--out", dir + "/run", "--set", "services.dem.launch=false",
                                "--set", "services.dem.endpoint=" + demEp, "--set",
                                "services.cfd.launch=false", "--set",
                                "services.cfd.endpoint=" + cfdEp, "--set", "security.curve=off",
                                "--set", "security.allow_plain_remote=true"}),
                     dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(waitExit(dem, 10s).value_or(-1), 0) << readFile(dir + "/dem.err");
  EXPECT_EQ(waitExit(cfd, 10s).value_or(-1), 0) << readFile(dir + "/cfd.err");
  killGroup(dem);
  killGroup(cfd);
  EXPECT_EQ(h5py(dir + "/run/results.h5", "sorted(set(int(s) for s in f['series/stage'][:]))"),
            "[1, 2, 3, 4]");
  if (haveNetns) std::system((script + " down " + tag).c_str());
}
