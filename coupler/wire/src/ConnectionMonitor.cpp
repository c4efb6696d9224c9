#include "armorflow/wire/ConnectionMonitor.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <cstring>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/wire/AccessLog.hpp"

namespace armorflow::wire {
namespace {
std::atomic<int> g_monitorId{0};

// The peer's IP address of an open socket (no port: the same form as ZAP's address); for a unix
// socket the peer's pid and uid. "" when it cannot be read.
std::string peerAddress(int fd) {
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&ss), &len) != 0) return "";
  char buf[INET6_ADDRSTRLEN] = {};
  if (ss.ss_family == AF_INET) {
    const auto* a = reinterpret_cast<const sockaddr_in*>(&ss);
    if (::inet_ntop(AF_INET, &a->sin_addr, buf, sizeof buf)) return buf;
  } else if (ss.ss_family == AF_INET6) {
    const auto* a = reinterpret_cast<const sockaddr_in6*>(&ss);
    if (::inet_ntop(AF_INET6, &a->sin6_addr, buf, sizeof buf)) return buf;
  } else if (ss.ss_family == AF_UNIX) {
    ucred cred{};
    socklen_t cl = sizeof cred;
    if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &cl) == 0)
      return "local process " + std::to_string(cred.pid) + " (uid " + std::to_string(cred.uid) +
             ")";
  }
  return "";
}
}  // namespace

std::string describeHandshakeFailure(const HandshakeFailure& f) {
  std::ostringstream o;
  switch (f.event) {
    case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH:
      o << "refused by the server's ZAP handler (status " << f.value << ")";
      break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL:
      if (f.value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH)
        o << "ZeroMQ security mechanism mismatch (one side uses CURVE, the other does not)";
      else if (f.value == ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC)
        o << "the CURVE hand-shake failed its cryptographic check (the client expects another "
             "server key, or presents a public key without its secret)";
      else
        o << "ZMTP protocol error 0x" << std::hex << f.value << " during the hand-shake";
      break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL:
      o << "the peer closed the connection during the hand-shake ("
        << std::strerror(static_cast<int>(f.value)) << ")";
      break;
    default:
      o << "hand-shake event 0x" << std::hex << f.event;
  }
  return o.str();
}

ConnectionMonitor::ConnectionMonitor(zmq::context_t& ctx, zmq::socket_t& socket, AccessLog* access)
    : socket_(&socket), pair_(ctx, zmq::socket_type::pair), access_(access) {
  const std::string name = "inproc://armorflow-monitor-" + std::to_string(g_monitorId++);
  const int rc =
      zmq_socket_monitor(socket.handle(), name.c_str(),
                         ZMQ_EVENT_CONNECTED | ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED |
                             ZMQ_EVENT_HANDSHAKE_SUCCEEDED | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
                             ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | ZMQ_EVENT_HANDSHAKE_FAILED_AUTH |
                             ZMQ_EVENT_MONITOR_STOPPED);
  if (rc != 0) throw Error(ExitCode::Internal, "zmq_socket_monitor failed");
  pair_.set(zmq::sockopt::linger, 0);
  pair_.connect(name);
  // From here on the pair socket belongs to the thread (the thread start is a full barrier).
  thread_ = std::thread([this] { run(); });
}

ConnectionMonitor::~ConnectionMonitor() {
  zmq_socket_monitor(socket_->handle(), nullptr, 0);
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::optional<HandshakeFailure> ConnectionMonitor::failure() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failure_;
}

bool ConnectionMonitor::pull(bool block) {
  while (true) {
    zmq::message_t ev, addr;
    try {
      if (block) {
        zmq::pollitem_t item{pair_.handle(), 0, ZMQ_POLLIN, 0};
        zmq::poll(&item, 1, std::chrono::milliseconds(100));
        if (!(item.revents & ZMQ_POLLIN)) return true;
        block = false;
      }
      if (!pair_.recv(ev, zmq::recv_flags::dontwait)) return true;
      (void)pair_.recv(addr, zmq::recv_flags::dontwait);
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      return false;
    }
    // Frame 1: event id (16 bit) + value (32 bit); frame 2: the endpoint.
    Event e;
    if (ev.size() >= 6) {
      std::memcpy(&e.id, ev.data(), sizeof e.id);
      std::memcpy(&e.value, ev.data<char>() + 2, sizeof e.value);
    }
    if (e.id == ZMQ_EVENT_MONITOR_STOPPED) return false;
    queue_.push_back(e);
  }
}

void ConnectionMonitor::run() {
  bool running = true;
  while (running && !stop_.load()) {
    running = pull(queue_.empty());
    while (!queue_.empty()) {
      const Event e = queue_.front();
      queue_.pop_front();
      handle(e);
    }
  }
}

void ConnectionMonitor::handle(const Event& e) {
  const int fd = static_cast<int>(e.value);
  auto closedInQueue = [&] {
    for (const auto& q : queue_)
      if (q.id == ZMQ_EVENT_DISCONNECTED && static_cast<int>(q.value) == fd) return true;
    return false;
  };
  switch (e.id) {
    case ZMQ_EVENT_CONNECTED:
      connected_ = true;
      break;
    case ZMQ_EVENT_ACCEPTED: {
      connected_ = true;
      if (!access_) break;
      // libzmq emits DISCONNECTED before it closes the fd: while none is queued for this fd, the
      // fd is still this connection, before and after getpeername.
      std::string address;
      pull(false);
      if (!closedInQueue()) {
        address = peerAddress(fd);
        pull(false);
        if (closedInQueue()) address.clear();
      }
      addressOfFd_[fd] = address;
      break;
    }
    case ZMQ_EVENT_HANDSHAKE_SUCCEEDED:
      handshakeOk_ = true;
      break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL:
    case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL:
    case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH: {
      const HandshakeFailure f{e.id, e.value};
      auto rank = [](const HandshakeFailure& h) {
        if (h.event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) return 3;
        if (h.event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL)
          return h.value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH ? 2 : 1;
        return 0;
      };
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!failure_ || rank(f) > rank(*failure_)) failure_ = f;
      }
      // ZAP has logged its own refusals, with the address and the key.
      if (access_ && e.id != ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) {
        if (pendingFailure_) refuse(*pendingFailure_, -1);
        pendingFailure_ = f;  // libzmq's next event is the DISCONNECTED of this connection
      }
      break;
    }
    case ZMQ_EVENT_DISCONNECTED:
      if (connected_) lost_ = true;  // a reconnect after a loss does not undo the loss
      if (pendingFailure_) {
        refuse(*pendingFailure_, fd);
        pendingFailure_.reset();
      }
      addressOfFd_.erase(fd);
      break;
    default:
      break;
  }
}

void ConnectionMonitor::refuse(const HandshakeFailure& f, int fd) {
  const auto it = addressOfFd_.find(fd);
  access_->refused(it == addressOfFd_.end() ? std::string() : it->second, "",
                   describeHandshakeFailure(f));
}

}  // namespace armorflow::wire
