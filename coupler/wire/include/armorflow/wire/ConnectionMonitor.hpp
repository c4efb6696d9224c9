#pragma once
// Watches one ZeroMQ socket through zmq_socket_monitor on its own thread: whether a peer ever
// connected, whether a connection was lost, and ZMTP hand-shake failures (wrong mechanism, CURVE
// cryptography, ZAP refusal). On a CURVE server (`access` given) every hand-shake failure that
// ZAP did not see is logged there as a refusal.
//
// The peer's address: libzmq 4.3 gives a bound socket's monitor only the local endpoint, and
// ZAP is not asked when a hand-shake fails before it (no CURVE, or a key without its secret).
// The address is read with getpeername() on the fd of the ACCEPTED event, on this thread, and
// only kept when the connection was provably still open when it was read (its DISCONNECTED
// event, which libzmq emits before closing the fd, had not arrived), so an address is never
// that of another connection; otherwise it is reported as not known. On loopback about 9 of 10
// fast-failing connections are caught in time (docs/security.md).
#include <zmq.hpp>

#include <atomic>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace armorflow::wire {

class AccessLog;

struct HandshakeFailure {
  std::uint16_t event = 0;  // ZMQ_EVENT_HANDSHAKE_FAILED_{NO_DETAIL,PROTOCOL,AUTH}
  std::uint32_t value = 0;  // errno, ZMQ_PROTOCOL_ERROR_* or the ZAP status code
};
// "ZeroMQ mechanism mismatch (one side uses CURVE, the other not)", "ZAP status 400", ...
std::string describeHandshakeFailure(const HandshakeFailure& f);

class ConnectionMonitor {
 public:
  ConnectionMonitor(zmq::context_t& ctx, zmq::socket_t& socket, AccessLog* access);
  // Stops the monitor of the socket (call before the socket closes: the owner destroys this
  // first) and joins the thread.
  ~ConnectionMonitor();
  ConnectionMonitor(const ConnectionMonitor&) = delete;
  ConnectionMonitor& operator=(const ConnectionMonitor&) = delete;

  bool everConnected() const { return connected_.load(); }
  bool lost() const { return lost_.load(); }
  bool handshakeSucceeded() const { return handshakeOk_.load(); }
  // The most telling hand-shake failure seen, if any: a ZAP refusal, then a mechanism
  // mismatch, then another protocol error, then a closed connection (the side that fails a
  // check often sees only the peer's close first, and the telling event on a retry).
  std::optional<HandshakeFailure> failure() const;

 private:
  struct Event {
    std::uint16_t id = 0;
    std::uint32_t value = 0;
  };
  void run();
  bool pull(bool block);  // appends the waiting events to queue_; false when monitoring stopped
  void handle(const Event& e);
  void refuse(const HandshakeFailure& f, int fd);
  zmq::socket_t* socket_;
  zmq::socket_t pair_;
  AccessLog* access_;
  std::deque<Event> queue_;
  std::map<int, std::string> addressOfFd_;          // thread only
  std::optional<HandshakeFailure> pendingFailure_;  // thread only: waits for its DISCONNECTED
  std::atomic<bool> connected_{false}, lost_{false}, handshakeOk_{false}, stop_{false};
  mutable std::mutex mutex_;
  std::optional<HandshakeFailure> failure_;
  std::thread thread_;
};

}  // namespace armorflow::wire
