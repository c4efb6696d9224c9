#pragma once
// One end of a coupler <-> service connection: a ZeroMQ DEALER socket that binds (service) or
// connects (coupler). It stamps outgoing headers (version, sender, sequence), checks incoming
// sequence numbers (a gap or repeat is an out-of-order error), refuses frames above the expected
// size before they are allocated (ZMQ_MAXMSGSIZE), and watches the connection with a socket
// monitor so a vanished peer or a failed hand-shake is seen at once. With CurveOptions the
// connection is encrypted and authenticated with CURVE (Curve.hpp, docs/security.md).
#include <zmq.hpp>

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "armorflow/wire/Codec.hpp"
#include "armorflow/wire/ConnectionMonitor.hpp"
#include "armorflow/wire/Curve.hpp"
#include "armorflow/wire/Messages.hpp"

namespace armorflow::wire {

struct ChannelOptions {
  Role self = Role::Unspecified;
  std::string peerName = "peer";        // for messages: "dem_service (tcp://127.0.0.1:5601)"
  std::int64_t maxMessageBytes = 1LL << 30;  // ZMQ_MAXMSGSIZE: larger frames are refused
  int lingerMs = 0;
  CurveOptions curve;           // disabled: plain (ZeroMQ NULL mechanism)
  AccessLog* access = nullptr;  // CURVE server: where hand-shake refusals are logged
};

class Channel {
 public:
  enum class Mode { Bind, Connect };
  Channel(zmq::context_t& ctx, const std::string& endpoint, Mode mode, ChannelOptions opt);
  ~Channel();
  Channel(const Channel&) = delete;
  Channel& operator=(const Channel&) = delete;

  // Sends m; header.sender, protocolVersion and sequence are filled in here.
  void send(Message m);
  // Waits up to `timeout` for one message (nothing on timeout). Throws armorflow::Error for a
  // malformed, out-of-order or wrong-version message, naming the peer.
  std::optional<Message> receive(std::chrono::milliseconds timeout);
  // True once the monitor saw a connection close (crash, or a refused oversized frame).
  bool peerLost();
  bool everConnected();
  // A failed ZMTP hand-shake with a peer (wrong mechanism, CURVE check, ZAP refusal), and
  // whether any hand-shake succeeded.
  std::optional<HandshakeFailure> handshakeFailure() const { return monitor_->failure(); }
  bool handshakeSucceeded() const { return monitor_->handshakeSucceeded(); }
  const CurveOptions& curve() const { return opt_.curve; }
  void setGrid(const GridSpec& g) { ctx_.grid = g; }
  // Decode porosity and particle arrays as ParticleFrames (DecodeContext::keepParticleFrames).
  void setKeepParticleFrames(bool keep) { ctx_.keepParticleFrames = keep; }
  // Reset the expected incoming sequence (a new coupler connected to a waiting service).
  void resetSequence() { lastIn_ = 0; }
  const std::string& endpoint() const { return endpoint_; }
  // Wall time spent encoding+sending and receiving+decoding (not waiting), s.
  double codecSeconds() const { return codecSeconds_; }
  // The same spans' CPU time of the calling thread, s (the rest of the wall: waiting for a core).
  double codecCpuSeconds() const { return codecCpuSeconds_; }
  const std::string& peerName() const { return ctx_.peer; }
  zmq::socket_t& socket() { return socket_; }

 private:
  std::string endpoint_;
  ChannelOptions opt_;
  zmq::socket_t socket_;
  std::unique_ptr<ConnectionMonitor> monitor_;  // destroyed before socket_
  DecodeContext ctx_;
  std::uint64_t seqOut_ = 0, lastIn_ = 0;
  double codecSeconds_ = 0;
  double codecCpuSeconds_ = 0;
};


}  // namespace armorflow::wire
