#pragma once
// The coupler's end of one service: requests and replies with liveness supervision. While it
// waits for a reply it watches, in order: the reply itself, the service's heartbeats (a silence
// longer than the timeout is a hang), the connection (a vanished peer), an optional liveness
// probe (e.g. waitpid on a local child) and a stop flag (SIGINT/SIGTERM). Every failure throws
// armorflow::Error naming the service and the cause.
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armorflow/common/Error.hpp"
#include "armorflow/wire/Channel.hpp"

namespace armorflow::wire {

struct PeerOptions {
  std::string name;                              // "dem_service"
  std::string endpoint;                          // where it listens
  Role role = Role::Unspecified;
  std::chrono::milliseconds heartbeatTimeout{10000};
  std::chrono::milliseconds connectTimeout{20000};  // for the first reply (start-up)
  std::int64_t maxMessageBytes = 1LL << 30;
  // Returns a description if the peer's process is known to be dead ("killed by signal 9").
  std::function<std::optional<std::string>()> liveness;
  const std::atomic<bool>* stop = nullptr;
  CurveOptions curve;  // the coupler's end (a CURVE client) when enabled
};

class PeerLink {
 public:
  PeerLink(zmq::context_t& ctx, PeerOptions opt);
  void send(Body body, std::uint64_t step, double time);
  // Waits for the reply to the last request; a reply of another kind than T is an error naming
  // both, an Error message from the peer is rethrown with its code.
  template <class T>
  T await(const char* expected) {
    Message m = awaitAny();
    if (auto* p = std::get_if<T>(&m.body)) {
      lastHeader_ = m.header;
      return std::move(*p);
    }
    throw unexpected(expected, m);
  }
  template <class T>
  T request(Body body, std::uint64_t step, double time, const char* expected) {
    send(std::move(body), step, time);
    return await<T>(expected);
  }
  // Polls for incoming messages without blocking; returns a reply when one is complete.
  std::optional<Message> poll(std::chrono::milliseconds timeout);
  // Liveness check: process, connection, stop flag; the heartbeat timeout applies only while a
  // reply is outstanding (an idle service sends nothing). An idle peer is pinged with a
  // Heartbeat every few seconds so that it knows the coupler is alive.
  void checkAlive();
  bool awaitingReply() const { return outstanding_ > 0; }
  const Header& lastHeader() const { return lastHeader_; }
  const std::string& name() const { return opt_.name; }
  const PeerOptions& options() const { return opt_; }
  Channel& channel() { return channel_; }
  void setGrid(const GridSpec& g) { channel_.setGrid(g); }
  // Seconds spent encoding, sending, receiving and decoding on the coupler's side.
  double codecSeconds() const { return channel_.codecSeconds(); }
  double codecCpuSeconds() const { return channel_.codecCpuSeconds(); }

 private:
  Message awaitAny();
  void checkHandshake() const;
  armorflow::Error unexpected(const char* expected, const Message& m) const;
  PeerOptions opt_;
  Channel channel_;
  std::chrono::steady_clock::time_point lastHeard_;
  Header lastHeader_;
  bool gotFirst_ = false;
  std::size_t outstanding_ =
      0;  // requests sent whose reply has not come (more than one: pipelined)
  std::chrono::steady_clock::time_point lastSent_;
};

// Waits until every listed peer has delivered one reply (in any order); returns them in the
// order of `peers`. The caller checks each reply's kind. `onArrival(i, reply, pending)` runs as
// each reply comes in (`pending`: replies still outstanding); a reply it moves from is returned
// moved-from.
std::vector<Message> awaitAll(
    const std::vector<PeerLink*>& peers,
    const std::function<void(std::size_t, Message&, std::size_t)>& onArrival = {});

}  // namespace armorflow::wire
