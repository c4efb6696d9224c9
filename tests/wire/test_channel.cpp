// Channel, service state machine and supervised peer link over real ZeroMQ sockets (ipc in a
// temporary folder; no child processes).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>
#include <vector>

#include "TempDir.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/wire/Channel.hpp"
#include "armorflow/wire/PeerLink.hpp"
#include "armorflow/wire/ServiceLoop.hpp"

using namespace armorflow;
using namespace armorflow::wire;
using namespace std::chrono_literals;

namespace {
// In a fresh directory of this test process, removed with it (TempDir.hpp): a socket file a
// test leaves behind (a peer closed abruptly) goes too.
std::string endpoint(const char* tag) {
  static const std::string dir = armorflow::testing::freshTempDir("wire");
  return "ipc://" + dir + "/" + tag + ".sock";
}

class FakeSolver : public SolverHandler {
 public:
  std::chrono::milliseconds advanceDelay{0};
  std::atomic<bool> advanceFails{false};    // throws a numerical Error after the delay
  std::vector<std::thread::id> computedOn;  // the thread of every request
  HelloReply hello(const Hello&) override {
    computedOn.push_back(std::this_thread::get_id());
    return {"fake", "1", Role::Dem, {"two_way"}};
  }
  SetupReply setup(const RunSetup&) override {
    computedOn.push_back(std::this_thread::get_id());
    SetupReply r;
    r.stableTimeStep = 1e-4;
    return r;
  }
  void timeStep(const TimeStep&) override { computedOn.push_back(std::this_thread::get_id()); }
  AdvanceReply advance(const Advance& a, const Header&) override {
    computedOn.push_back(std::this_thread::get_id());
    std::this_thread::sleep_for(advanceDelay);
    if (advanceFails) throw Error(ExitCode::Numerical, "fake solver: NaN in body 7 at t = 0.25 s");
    AdvanceReply r;
    r.stage = a.stage;
    r.reachedTime = a.targetTime;
    return r;
  }
  OutputReply output(const OutputRequest&) override { return {}; }
  CheckpointReply checkpoint(const CheckpointRequest&) override { return {}; }
  void restart(const RestartRequest&) override {}
};

struct ServiceThread {
  std::atomic<bool> stop{false};
  std::thread t;
  int rc = -1;
  ServiceThread(const std::string& ep, FakeSolver& solver,
                std::chrono::milliseconds heartbeatInterval = 50ms) {
    t = std::thread([&, ep, heartbeatInterval] {
      id = std::this_thread::get_id();
      ServiceOptions o;
      o.endpoint = ep;
      o.role = Role::Dem;
      o.name = "fake_service";
      o.heartbeatInterval = heartbeatInterval;  // the service's own, until RunSetup
      o.idleTimeout = 5000ms;
      o.stop = &stop;
      rc = runService(o, solver);
    });
  }
  ~ServiceThread() {
    stop = true;
    t.join();
  }
  std::thread::id id;  // the thread runService ran on (read after a reply: set before it binds)
};

// The coupler's RunSetup with its heartbeat interval (s), which the service adopts.
RunSetup setupBeatingEvery(double seconds) {
  RunSetup s;
  s.heartbeatInterval = seconds;
  return s;
}

PeerOptions peer(const std::string& ep, std::chrono::milliseconds hb = 1000ms) {
  PeerOptions p;
  p.name = "fake_service";
  p.endpoint = ep;
  p.role = Role::Dem;
  p.heartbeatTimeout = hb;
  p.connectTimeout = 3000ms;
  return p;
}

// Hello, RunSetup (heartbeats every 50 ms) and TimeStep: the service is then Running.
void startRun(PeerLink& link) {
  link.request<HelloReply>(Hello{"t", "1", Role::Dem}, 0, 0.0, "HelloReply");
  link.request<SetupReply>(setupBeatingEvery(0.05), 0, 0.0, "SetupReply");
  link.request<Ack>(TimeStep{1, 1, 1, 1}, 0, 0.0, "Ack");
}
}  // namespace

TEST(ServiceLoop, FullSequenceAndShutdown) {
  FakeSolver solver;
  const auto ep = endpoint("seq");
  ServiceThread svc(ep, solver);
  zmq::context_t ctx(1);
  PeerLink link(ctx, peer(ep));
  auto hello = link.request<HelloReply>(Hello{"test", "1", Role::Dem}, 0, 0.0, "HelloReply");
  EXPECT_EQ(hello.solverName, "fake");
  RunSetup setup;
  setup.grid.counts = {2, 2, 2};
  EXPECT_EQ(link.request<SetupReply>(setup, 0, 0.0, "SetupReply").stableTimeStep, 1e-4);
  link.request<Ack>(TimeStep{1e-4, 1e-3, 1e-3, 10}, 0, 0.0, "Ack");
  auto r = link.request<AdvanceReply>(
      Advance{Stage::TwoWay, 0.5, 1.0, true, {}, {}, {}, {}, {}, {}}, 1, 0.0, "AdvanceReply");
  EXPECT_EQ(r.reachedTime, 0.5);
  link.request<Ack>(Shutdown{"done"}, 1, 0.5, "Ack");
  svc.t.join();
  svc.t = std::thread([] {});
  EXPECT_EQ(svc.rc, 0);
}

TEST(ServiceLoop, OutOfOrderRequestIsAnErrorNamingExpectedAndReceived) {
  FakeSolver solver;
  const auto ep = endpoint("order");
  ServiceThread svc(ep, solver);
  zmq::context_t ctx(1);
  PeerLink link(ctx, peer(ep));
  link.request<HelloReply>(Hello{"test", "1", Role::Dem}, 0, 0.0, "HelloReply");
  try {
    link.request<AdvanceReply>(Advance{Stage::TwoWay, 1, 1, false, {}, {}, {}, {}, {}, {}}, 1, 0.0,
                               "AdvanceReply");
    FAIL() << "expected the service to refuse";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Peer);
    const std::string m = e.what();
    EXPECT_NE(m.find("expected RunSetup, received Advance"), std::string::npos) << m;
  }
}

TEST(ServiceLoop, HeartbeatsKeepALongComputationAlive) {
  FakeSolver solver;
  solver.advanceDelay = 1500ms;  // longer than the heartbeat timeout below
  const auto ep = endpoint("hb");
  ServiceThread svc(ep, solver);
  zmq::context_t ctx(1);
  PeerLink link(ctx, peer(ep, 600ms));
  startRun(link);
  auto r = link.request<AdvanceReply>(Advance{Stage::TwoWay, 2.0, 1, false, {}, {}, {}, {}, {}, {}},
                                      1, 0.0, "AdvanceReply");
  EXPECT_EQ(r.reachedTime, 2.0);
}

// The service beats at the interval the coupler's RunSetup gives, not at its own.
TEST(ServiceLoop, HeartbeatsFollowTheIntervalOfTheCouplersRunSetup) {
  FakeSolver solver;
  solver.advanceDelay = 900ms;
  const auto ep = endpoint("hbset");
  // The service's own interval is longer than the coupler's heartbeat timeout below.
  ServiceThread svc(ep, solver, 2000ms);
  zmq::context_t ctx(1);
  PeerLink link(ctx, peer(ep, 400ms));
  startRun(link);
  EXPECT_EQ(
      link.request<AdvanceReply>(Advance{Stage::TwoWay, 2.0, 1, false, {}, {}, {}, {}, {}, {}}, 1,
                                 0.0, "AdvanceReply")
          .reachedTime,
      2.0);
}

// The solver computes on the thread that runs the service (no hand-off to a worker and back on
// the request's path), every request on the same one (OpenMP keeps its team per thread).
TEST(ServiceLoop, EveryRequestIsComputedOnTheThreadThatRunsTheService) {
  FakeSolver solver;
  solver.advanceDelay = 120ms;  // heartbeats (every 50 ms) go out meanwhile from their own thread
  const auto ep = endpoint("thread");
  ServiceThread svc(ep, solver);
  zmq::context_t ctx(1);
  PeerLink link(ctx, peer(ep, 1000ms));
  startRun(link);
  for (int i = 1; i <= 3; ++i)
    EXPECT_EQ(link.request<AdvanceReply>(
                      Advance{Stage::TwoWay, 1.0 * i, 1, false, {}, {}, {}, {}, {}, {}}, i, 0.0,
                      "AdvanceReply")
                  .reachedTime,
              1.0 * i);
  link.request<Ack>(Shutdown{"done"}, 4, 3.0, "Ack");
  svc.t.join();
  svc.t = std::thread([] {});
  EXPECT_EQ(svc.rc, 0);
  ASSERT_EQ(solver.computedOn.size(), 6u);
  for (const auto& id : solver.computedOn) EXPECT_EQ(id, svc.id);
}

// A solver's error thrown while heartbeats are going out comes back as an Error message with its
// code and text, and the service answers the next request.
TEST(ServiceLoop, ASolverErrorDuringHeartbeatsComesBackNamedAndTheServiceGoesOn) {
  FakeSolver solver;
  solver.advanceDelay = 180ms;
  solver.advanceFails = true;
  const auto ep = endpoint("fail");
  ServiceThread svc(ep, solver);
  zmq::context_t ctx(1);
  PeerLink link(ctx, peer(ep, 1000ms));
  startRun(link);
  try {
    link.request<AdvanceReply>(Advance{Stage::TwoWay, 0.5, 1, false, {}, {}, {}, {}, {}, {}}, 1,
                               0.0, "AdvanceReply");
    FAIL() << "expected the solver's error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    const std::string m = e.what();
    EXPECT_NE(m.find("fake solver: NaN in body 7 at t = 0.25 s"), std::string::npos) << m;
  }
  solver.advanceFails = false;
  EXPECT_EQ(
      link.request<AdvanceReply>(Advance{Stage::TwoWay, 0.5, 1, false, {}, {}, {}, {}, {}, {}}, 2,
                                 0.0, "AdvanceReply")
          .reachedTime,
      0.5);
}

TEST(PeerLink, SilentPeerIsDeclaredHungWithinTheTimeout) {
  zmq::context_t ctx(1);
  const auto ep = endpoint("silent");
  zmq::socket_t mute(ctx, zmq::socket_type::dealer);  // accepts, never answers
  mute.bind(ep);
  PeerOptions p = peer(ep, 300ms);
  p.connectTimeout = 400ms;
  PeerLink link(ctx, p);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    link.request<HelloReply>(Hello{}, 0, 0.0, "HelloReply");
    FAIL();
  } catch (const Error& e) {
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(e.code(), ExitCode::Timeout);
    EXPECT_NE(std::string(e.what()).find("sent nothing"), std::string::npos) << e.what();
    EXPECT_GE(dt, 0.4);
    EXPECT_LT(dt, 1.5);  // detection within the limit plus one poll period
  }
}

TEST(Channel, OutOfSequenceMessageIsRefused) {
  zmq::context_t ctx(1);
  const auto ep = endpoint("seqgap");
  ChannelOptions a, b;
  a.peerName = "left";
  b.peerName = "right";
  Channel left(ctx, ep, Channel::Mode::Bind, a);
  Channel right(ctx, ep, Channel::Mode::Connect, b);
  Message m;
  m.body = Heartbeat{};
  right.send(m);
  ASSERT_TRUE(left.receive(2000ms));
  // Forge a message with a sequence gap straight onto the socket.
  Message forged;
  forged.header.sequence = 5;
  forged.body = Heartbeat{};
  auto frames = encode(forged);
  right.socket().send(frames[0], zmq::send_flags::none);
  try {
    left.receive(2000ms);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected sequence 2, received 5"), std::string::npos)
        << e.what();
  }
}

TEST(Channel, OversizedFrameIsRefusedBeforeAllocation) {
  zmq::context_t ctx(1);
  const auto ep = endpoint("big");
  ChannelOptions small;
  small.peerName = "receiver";
  small.maxMessageBytes = 1024;
  Channel rx(ctx, ep, Channel::Mode::Bind, small);
  zmq::socket_t tx(ctx, zmq::socket_type::dealer);
  tx.connect(ep);
  std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(rx.everConnected());
  std::string big(1 << 20, 'x');
  tx.send(zmq::buffer(big), zmq::send_flags::none);
  const auto t0 = std::chrono::steady_clock::now();
  bool lost = false;
  while (std::chrono::steady_clock::now() - t0 < 3s && !lost) {
    EXPECT_FALSE(rx.receive(20ms));  // never delivered
    lost = rx.peerLost();
  }
  EXPECT_TRUE(lost) << "the connection carrying the oversized frame must be dropped";
}
