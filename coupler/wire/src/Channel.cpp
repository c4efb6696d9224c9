#include "armorflow/wire/Channel.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>

#include "armorflow/common/Error.hpp"

namespace armorflow::wire {
namespace {
std::atomic<int> g_monitorId{0};
}

Channel::Channel(zmq::context_t& ctx, const std::string& endpoint, Mode mode, ChannelOptions opt)
    : endpoint_(endpoint), opt_(std::move(opt)), socket_(ctx, zmq::socket_type::dealer),
      monitor_(ctx, zmq::socket_type::pair) {
  ctx_.peer = opt_.peerName;
  socket_.set(zmq::sockopt::linger, opt_.lingerMs);
  socket_.set(zmq::sockopt::maxmsgsize, opt_.maxMessageBytes);
  socket_.set(zmq::sockopt::sndhwm, 16);
  // A send never blocks for long: with no connected peer (it vanished) it fails after 2 s.
  socket_.set(zmq::sockopt::sndtimeo, 2000);
  socket_.set(zmq::sockopt::rcvhwm, 16);
  // Monitor first, so no connection event is missed.
  const std::string mon = "inproc://armorflow-monitor-" + std::to_string(g_monitorId++);
  const int rc = zmq_socket_monitor(socket_.handle(), mon.c_str(),
                                    ZMQ_EVENT_CONNECTED | ZMQ_EVENT_ACCEPTED |
                                        ZMQ_EVENT_DISCONNECTED);
  if (rc != 0) throw Error(ExitCode::Internal, "zmq_socket_monitor failed");
  monitor_.connect(mon);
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

Channel::~Channel() {
  zmq_socket_monitor(socket_.handle(), nullptr, 0);
}

void Channel::pollMonitor() {
  while (true) {
    zmq::message_t ev;
    if (!monitor_.recv(ev, zmq::recv_flags::dontwait)) return;
    std::uint16_t event = 0;
    if (ev.size() >= sizeof(event)) std::memcpy(&event, ev.data(), sizeof(event));
    zmq::message_t addr;
    (void)monitor_.recv(addr, zmq::recv_flags::dontwait);
    if (event == ZMQ_EVENT_CONNECTED || event == ZMQ_EVENT_ACCEPTED) {
      connected_ = true;  // a reconnect after a loss does not undo the loss
    } else if (event == ZMQ_EVENT_DISCONNECTED && connected_) {
      lost_ = true;
    }
  }
}

bool Channel::peerLost() {
  pollMonitor();
  return lost_;
}
bool Channel::everConnected() {
  pollMonitor();
  return connected_;
}

void Channel::send(Message m) {
  const auto t0 = std::chrono::steady_clock::now();
  m.header.protocolVersion = m.header.protocolVersion == 0 ? kProtocolVersion : m.header.protocolVersion;
  m.header.sender = opt_.self;
  m.header.sequence = ++seqOut_;
  auto frames = encode(m);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto flags = i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none;
    if (!socket_.send(frames[i], flags))
      throw peerError("cannot send to " + opt_.peerName + " at " + endpoint_);
  }
  codecSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::optional<Message> Channel::receive(std::chrono::milliseconds timeout) {
  zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
  try {
    zmq::poll(&item, 1, timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return std::nullopt;  // a signal: the caller checks its stop flag
    throw;
  }
  if (!(item.revents & ZMQ_POLLIN)) {
    pollMonitor();
    return std::nullopt;
  }
  const auto t0 = std::chrono::steady_clock::now();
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
  return m;
}

}  // namespace armorflow::wire
