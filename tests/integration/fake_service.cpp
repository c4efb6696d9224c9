// A misbehaving protocol peer for the fault tests. It binds like a service and, depending on
// --mode, answers the coupler's Hello with:
//   garbage   bytes that are not a protocol envelope
//   oversized a frame larger than the coupler's limit
//   version   a HelloReply with protocol version 2
//   silent    nothing at all (accepts the connection, never replies)
//   order     a SetupReply instead of a HelloReply (out of order)
#include <zmq.hpp>

#include <chrono>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>

#include "armorflow/v1/coupling.pb.h"

int main(int argc, char** argv) {
  std::string endpoint, mode = "garbage";
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--listen") endpoint = argv[i + 1];
    if (std::string(argv[i]) == "--mode") mode = argv[i + 1];
  }
  zmq::context_t ctx(1);
  zmq::socket_t s(ctx, zmq::socket_type::dealer);
  s.set(zmq::sockopt::linger, 1000);
  s.bind(endpoint);
  std::cerr << "fake_service (" << mode << ") on " << endpoint << std::endl;
  zmq::message_t in;
  (void)s.recv(in);  // the Hello (ignored)
  while (in.more()) (void)s.recv(in);
  auto envelope = [](std::uint32_t version, bool setupReply) {
    armorflow::v1::Envelope env;
    env.mutable_header()->set_protocol_version(version);
    env.mutable_header()->set_sender(armorflow::v1::ROLE_CFD);
    env.mutable_header()->set_sequence(1);
    if (setupReply) {
      env.mutable_setup_reply()->set_stable_time_step(1e-3);
    } else {
      auto* h = env.mutable_hello_reply();
      h->set_solver_name("fake");
      h->set_role(armorflow::v1::ROLE_CFD);
    }
    std::string out;
    env.SerializeToString(&out);
    return out;
  };
  if (mode == "garbage") {
    const std::string g = "\x13\x37 this is not a protocol envelope \xff\xfe";
    s.send(zmq::buffer(g), zmq::send_flags::none);
  } else if (mode == "oversized") {
    std::string big(8u << 20, 'x');
    s.send(zmq::buffer(big), zmq::send_flags::none);
  } else if (mode == "version") {
    s.send(zmq::buffer(envelope(2, false)), zmq::send_flags::none);
  } else if (mode == "order") {
    s.send(zmq::buffer(envelope(1, true)), zmq::send_flags::none);
  }
  // Stay alive (silent) until the coupler stops us.
  std::this_thread::sleep_for(std::chrono::seconds(120));
  return 0;
}
