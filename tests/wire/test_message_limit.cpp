// ZMQ_MAXMSGSIZE from the run's sizes on both ends (wire/MessageLimit.hpp): the limit formula,
// a service that refuses an oversized frame from the coupler before allocating it (the
// connection is dropped), and a service that refuses a run whose frames would not fit the limit
// it was started with. The other direction (a service's oversized frame to the coupler) is
// tests/integration/test_faults.cpp OversizedFrameIsRefusedAndTheConnectionDropped.
#include <gtest/gtest.h>

#include <chrono>
#include <limits>
#include <thread>

#include "TempDir.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/wire/MessageLimit.hpp"
#include "armorflow/wire/PeerLink.hpp"
#include "armorflow/wire/ServiceLoop.hpp"

using namespace armorflow;
using namespace armorflow::wire;
using namespace std::chrono_literals;

namespace {
// In a fresh directory of this test process, removed with it (TempDir.hpp).
std::string endpoint(const char* tag) {
  static const std::string dir = armorflow::testing::freshTempDir("wire-limit");
  return "ipc://" + dir + "/" + tag + ".sock";
}

class CountingSolver : public SolverHandler {
 public:
  std::uint64_t particles = 0;
  int setups = 0;
  HelloReply hello(const Hello&) override { return {"fake", "1", Role::Cfd, {}}; }
  SetupReply setup(const RunSetup&) override {
    ++setups;
    SetupReply r;
    r.stableTimeStep = 1e-3;
    r.particleCount = particles;
    return r;
  }
  void timeStep(const TimeStep&) override {}
  AdvanceReply advance(const Advance&, const Header&) override { return {}; }
  OutputReply output(const OutputRequest&) override { return {}; }
  CheckpointReply checkpoint(const CheckpointRequest&) override { return {}; }
  void restart(const RestartRequest&) override {}
};

struct Service {
  std::atomic<bool> stop{false};
  std::thread t;
  Service(const std::string& ep, CountingSolver& solver, std::int64_t maxBytes) {
    t = std::thread([&, ep, maxBytes] {
      ServiceOptions o;
      o.endpoint = ep;
      o.role = Role::Cfd;
      o.name = "small_service";
      o.heartbeatInterval = 50ms;
      o.idleTimeout = 5000ms;
      o.maxMessageBytes = maxBytes;
      o.stop = &stop;
      (void)runService(o, solver);
    });
  }
  ~Service() {
    stop = true;
    t.join();
  }
};

PeerOptions peer(const std::string& ep) {
  PeerOptions p;
  p.name = "small_service";
  p.endpoint = ep;
  p.role = Role::Cfd;
  p.heartbeatTimeout = 2000ms;
  p.connectTimeout = 3000ms;
  return p;
}
}  // namespace

TEST(MessageLimit, GrowsWithCellsAndParticlesAboveA64MiBFloor) {
  EXPECT_EQ(expectedFrameBytes(1000, 10), 256u * 1000 + 2048u * 10);
  EXPECT_EQ(frameLimit(1000, 10), 64LL << 20);  // small runs: the floor
  // 1e6 cells and 1e5 particles: twice 256e6 + 204.8e6 bytes.
  EXPECT_EQ(frameLimit(1000000, 100000), 2LL * (256LL * 1000000 + 2048LL * 100000));
  // Counts from a peer cannot wrap the product around to a small limit.
  const auto huge = std::numeric_limits<std::uint64_t>::max() / 1000;
  EXPECT_EQ(expectedFrameBytes(0, huge), std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(frameLimit(0, huge), std::numeric_limits<std::int64_t>::max());
}

TEST(MessageLimit, ServiceDropsAnOversizedFrameFromTheCouplerBeforeAllocatingIt) {
  CountingSolver solver;
  const auto ep = endpoint("drop");
  Service svc(ep, solver, 64 * 1024);
  zmq::context_t ctx(1);
  PeerLink link(ctx, peer(ep));
  link.request<HelloReply>(Hello{"test", "1", Role::Cfd}, 0, 0.0, "HelloReply");
  RunSetup setup;
  setup.solverConfigYaml = std::string(256 * 1024, '#');  // one 256 KiB frame: 4x the limit
  try {
    link.request<SetupReply>(setup, 0, 0.0, "SetupReply");
    FAIL() << "the service must drop the connection";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Peer);
    EXPECT_NE(std::string(e.what()).find("small_service at " + ep + " dropped the connection"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(solver.setups, 0);  // never delivered to the solver
}

TEST(MessageLimit, ServiceRefusesARunWhoseFramesWouldNotFitItsLimit) {
  CountingSolver solver;
  solver.particles = 100;
  const auto ep = endpoint("refuse");
  Service svc(ep, solver, 1 << 20);  // 1 MiB
  zmq::context_t ctx(1);
  PeerLink link(ctx, peer(ep));
  link.request<HelloReply>(Hello{"test", "1", Role::Cfd}, 0, 0.0, "HelloReply");
  RunSetup setup;
  setup.grid.counts = {40, 20, 10};  // 8000 cells: 256 * 8000 + 2048 * 100 = 2252800 bytes
  try {
    link.request<SetupReply>(setup, 0, 0.0, "SetupReply");
    FAIL() << "the service must refuse the run";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    const std::string m = e.what();
    EXPECT_NE(m.find("small_service accepts frames of at most 1048576 bytes (--max-message-bytes)"
                     " but this run (8000 cells, 100 particles) may send frames of up to 2252800"
                     " bytes: start it with --max-message-bytes 67108864"),
              std::string::npos)
        << m;
  }
  // A grid that fits is accepted by the same service.
  setup.grid.counts = {10, 10, 2};  // 256 * 200 + 2048 * 100 = 256000 bytes
  EXPECT_EQ(link.request<SetupReply>(setup, 0, 0.0, "SetupReply").particleCount, 100u);
}
