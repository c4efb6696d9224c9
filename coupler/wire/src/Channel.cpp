#include "armorflow/wire/Channel.hpp"

#include <time.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "armorflow/common/Error.hpp"

namespace armorflow::wire {

namespace {
// CPU time of the calling thread, s: the codec's own work, against its wall time (which also
// holds the waits for a core while the solvers compute on a busy machine).
double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
}  // namespace

Channel::Channel(zmq::context_t& ctx, const std::string& endpoint, Mode mode, ChannelOptions opt)
    : endpoint_(endpoint), opt_(std::move(opt)), socket_(ctx, zmq::socket_type::dealer) {
  ctx_.peer = opt_.peerName;
  socket_.set(zmq::sockopt::linger, opt_.lingerMs);
  socket_.set(zmq::sockopt::maxmsgsize, opt_.maxMessageBytes);
  socket_.set(zmq::sockopt::sndhwm, 16);
  // A send never blocks for long: with no connected peer (it vanished) it fails after 2 s.
  socket_.set(zmq::sockopt::sndtimeo, 2000);
  socket_.set(zmq::sockopt::rcvhwm, 16);
  if (opt_.curve.enabled) {
    // Before bind/connect: the mechanism is fixed when a connection starts.
    const CurveOptions& c = opt_.curve;
    socket_.set(zmq::sockopt::curve_server, c.server ? 1 : 0);
    socket_.set(zmq::sockopt::curve_secretkey, c.secretKey);
    socket_.set(zmq::sockopt::curve_publickey, c.publicKey);
    if (!c.server) socket_.set(zmq::sockopt::curve_serverkey, c.serverKey);
    // The ZAP domain only names the requests; every CURVE request goes to the ZAP handler.
    if (c.server) socket_.set(zmq::sockopt::zap_domain, "armorflow");
    // A client that opens a connection and stalls is dropped after 10 s.
    socket_.set(zmq::sockopt::handshake_ivl, 10000);
  }
  // Monitor first, so no connection event is missed.
  monitor_ =
      std::make_unique<ConnectionMonitor>(ctx, socket_, opt_.curve.server ? opt_.access : nullptr);
  try {
    if (mode == Mode::Bind)
      socket_.bind(endpoint);
    else
      socket_.connect(endpoint);
  } catch (const zmq::error_t& e) {
    throw Error(ExitCode::Peer, std::string(mode == Mode::Bind ? "cannot bind " : "cannot connect to ") +
                                    endpoint + " (" + opt_.peerName + "): " + e.what());
  }
}

Channel::~Channel() { monitor_.reset(); }

bool Channel::peerLost() { return monitor_->lost(); }
bool Channel::everConnected() { return monitor_->everConnected(); }

void Channel::send(Message m) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = threadCpuSeconds();
  m.header.protocolVersion = m.header.protocolVersion == 0 ? kProtocolVersion : m.header.protocolVersion;
  m.header.sender = opt_.self;
  m.header.sequence = ++seqOut_;
  auto frames = encode(std::move(m));  // the arrays' buffers become the frames
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto flags = i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none;
    if (!socket_.send(frames[i], flags))
      throw peerError("cannot send to " + opt_.peerName + " at " + endpoint_);
  }
  codecSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  codecCpuSeconds_ += threadCpuSeconds() - c0;
}

std::optional<Message> Channel::receive(std::chrono::milliseconds timeout) {
  zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
  try {
    zmq::poll(&item, 1, timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return std::nullopt;  // a signal: the caller checks its stop flag
    throw;
  }
  if (!(item.revents & ZMQ_POLLIN)) return std::nullopt;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = threadCpuSeconds();
  std::vector<zmq::message_t> frames;
  while (true) {
    zmq::message_t f;
    if (!socket_.recv(f, zmq::recv_flags::dontwait)) break;
    const bool more = f.more();
    frames.push_back(std::move(f));
    if (!more) break;
    if (frames.size() > ctx_.maxFrames + 1) {
      // Drain the rest so the socket stays usable, then refuse.
      zmq::message_t rest;
      while (socket_.get(zmq::sockopt::rcvmore)) (void)socket_.recv(rest);
      throw peerError("malformed message from " + opt_.peerName + ": more than " +
                      std::to_string(ctx_.maxFrames) + " frames");
    }
  }
  Message m = decode(frames, ctx_);
  if (holds<Hello>(m) && m.header.sequence == 1) lastIn_ = 0;  // a (new) coupler starts over
  if (m.header.sequence != lastIn_ + 1)
    throw peerError("out-of-order message from " + opt_.peerName + ": expected sequence " +
                    std::to_string(lastIn_ + 1) + ", received " +
                    std::to_string(m.header.sequence) + " (" + kindName(m.body) + ")");
  lastIn_ = m.header.sequence;
  codecSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  codecCpuSeconds_ += threadCpuSeconds() - c0;
  return m;
}

}  // namespace armorflow::wire
