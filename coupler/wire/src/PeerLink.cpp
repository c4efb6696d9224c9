#include "armorflow/wire/PeerLink.hpp"

#include <cerrno>
#include <chrono>
#include <thread>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"

namespace armorflow::wire {

namespace {
ChannelOptions channelOptions(const PeerOptions& o) {
  ChannelOptions c;
  c.self = Role::Coupler;
  c.peerName = o.name + " (" + o.endpoint + ")";
  c.maxMessageBytes = o.maxMessageBytes;
  c.curve = o.curve;
  c.curve.server = false;
  return c;
}
double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

PeerLink::PeerLink(zmq::context_t& ctx, PeerOptions opt)
    : opt_(std::move(opt)),
      channel_(ctx, opt_.endpoint, Channel::Mode::Connect, channelOptions(opt_)),
      lastHeard_(std::chrono::steady_clock::now()) {}

void PeerLink::send(Body body, std::uint64_t step, double time) {
  Message m;
  m.header.step = step;
  m.header.time = time;
  m.body = std::move(body);
  const bool isPing = std::holds_alternative<Heartbeat>(m.body);
  // A refused connection has no pipe left: a send would wait for the send timeout and then
  // report less than the refusal.
  checkHandshake();
  try {
    channel_.send(std::move(m));
  } catch (const Error&) {
    checkHandshake();
    throw;
  }
  lastSent_ = std::chrono::steady_clock::now();
  if (!isPing) {
    if (outstanding_ == 0) lastHeard_ = lastSent_;  // the silence clock starts with the request
    ++outstanding_;
  }
}

void PeerLink::checkAlive() {
  if (opt_.stop && opt_.stop->load())
    throw Error(ExitCode::Interrupted, "interrupted (SIGINT/SIGTERM) while waiting for " + opt_.name);
  if (opt_.liveness) {
    if (auto dead = opt_.liveness())
      throw Error(ExitCode::ChildFailed, opt_.name + " " + *dead);
  }
  checkHandshake();
  if (channel_.peerLost()) {
    // A killed child's sockets close before the kernel makes it waitable: give the exit status
    // half a second to appear, so a crash is reported as the child's death, not as a drop.
    if (opt_.liveness)
      for (int i = 0; i < 50; ++i) {
        if (auto dead = opt_.liveness()) throw Error(ExitCode::ChildFailed, opt_.name + " " + *dead);
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    throw Error(ExitCode::Peer, opt_.name + " at " + opt_.endpoint +
                                    " dropped the connection (it crashed, or sent a frame larger "
                                    "than the limit of " +
                                    std::to_string(opt_.maxMessageBytes) + " bytes)");
  }
  if (outstanding_ == 0) {
    if (secondsSince(lastSent_) > 2.0) send(Heartbeat{0.0}, lastHeader_.step, lastHeader_.time);
    return;
  }
  const double silent = secondsSince(lastHeard_);
  const auto limit = gotFirst_ ? opt_.heartbeatTimeout : opt_.connectTimeout;
  if (silent * 1000.0 > static_cast<double>(limit.count()))
    throw Error(ExitCode::Timeout,
                fmt() << opt_.name << " at " << opt_.endpoint << " sent nothing (no reply, no heartbeat) for "
                      << silent << " s (limit " << static_cast<double>(limit.count()) / 1000.0
                      << " s): it hangs or is stopped");
}

std::optional<Message> PeerLink::poll(std::chrono::milliseconds timeout) {
  // The stop flag first: a peer that always answers at once must not hide a Ctrl-C.
  if (opt_.stop && opt_.stop->load())
    throw Error(ExitCode::Interrupted, "interrupted (SIGINT/SIGTERM) while waiting for " + opt_.name);
  auto m = channel_.receive(timeout);
  if (m) {
    lastHeard_ = std::chrono::steady_clock::now();
    if (std::holds_alternative<Heartbeat>(m->body)) return std::nullopt;
    gotFirst_ = true;
    if (outstanding_ > 0) --outstanding_;
    if (auto* e = std::get_if<ErrorMsg>(&m->body)) {
      const auto code = e->code >= 1 && e->code <= 8 ? static_cast<ExitCode>(e->code) : ExitCode::Peer;
      throw Error(code, opt_.name + " reported an error: " + e->text);
    }
    return m;
  }
  checkAlive();
  return std::nullopt;
}

Message PeerLink::awaitAny() {
  while (true) {
    if (auto m = poll(std::chrono::milliseconds(50))) return std::move(*m);
  }
}

// A refused hand-shake ends the run at once (not after the start-up timeout), naming the cause.
// Only failures before any successful hand-shake count: a connection lost later is reported
// as a dropped connection (checkAlive).
void PeerLink::checkHandshake() const {
  const auto f = channel_.handshakeFailure();
  if (!f || channel_.handshakeSucceeded()) return;
  const bool mismatch = f->event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL &&
                        f->value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH;
  const bool zap = f->event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH;
  const std::string who = opt_.name + " at " + opt_.endpoint;
  if (!opt_.curve.enabled && !mismatch && !zap)
    throw peerError(who + " failed the ZeroMQ hand-shake: " + describeHandshakeFailure(*f) +
                    ". If it requires CURVE, set security.curve: on and the key files "
                    "(docs/security.md)");
  if (zap)
    throw peerError(fmt() << who << " refused the coupler's CURVE key " << opt_.curve.publicKey
                          << " (ZAP status " << f->value
                          << "): add the coupler's public key file to the service's "
                             "--authorized-keys file (docs/security.md)");
  if (mismatch && opt_.curve.enabled)
    throw peerError(who + " does not use CURVE (" + describeHandshakeFailure(*f) +
                    "): start it with --curve-secret FILE --authorized-keys FILE "
                    "(docs/security.md)");
  if (mismatch)
    throw peerError(who + " requires CURVE, but the coupler connects without it (" +
                    describeHandshakeFailure(*f) +
                    "): set security.curve: on and the key files (docs/security.md)");
  throw peerError(fmt() << "the CURVE hand-shake with " << who << " failed: "
                        << describeHandshakeFailure(*f) << ". Check that the public key the "
                        << "coupler expects for it (" << opt_.curve.serverKey
                        << ") belongs to the service's --curve-secret (docs/security.md)");
}

Error PeerLink::unexpected(const char* expected, const Message& m) const {
  return peerError("protocol order violated by " + opt_.name + ": expected " + expected +
                   ", received " + kindName(m.body));
}

std::vector<Message> awaitAll(
    const std::vector<PeerLink*>& peers,
    const std::function<void(std::size_t, Message&, std::size_t)>& onArrival) {
  std::vector<std::optional<Message>> got(peers.size());
  std::size_t remaining = peers.size();
  std::vector<zmq::pollitem_t> items(peers.size());
  while (remaining > 0) {
    // One wait on every socket still owed a reply: whichever answers first is read at once.
    for (std::size_t i = 0; i < peers.size(); ++i)
      items[i] = {got[i] ? nullptr : peers[i]->channel().socket().handle(), 0,
                  static_cast<short>(got[i] ? 0 : ZMQ_POLLIN), 0};
    try {
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(50));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;  // a signal: the peers' poll checks the stop flag
    }
    for (std::size_t i = 0; i < peers.size(); ++i) {
      if (got[i]) {
        peers[i]->checkAlive();
        continue;
      }
      if (auto m = peers[i]->poll(std::chrono::milliseconds(0))) {
        got[i] = std::move(m);
        --remaining;
        if (onArrival) onArrival(i, *got[i], remaining);
      }
    }
  }
  std::vector<Message> out;
  for (auto& g : got) out.push_back(std::move(*g));
  return out;
}

}  // namespace armorflow::wire
