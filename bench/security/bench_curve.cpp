// bench_curve: what ZeroMQ CURVE costs on a service connection (docs/security.md), plain vs
// CURVE in the same run (the machine is shared and noisy: compare within a run only).
//   1. Connection: from connect() to the first echoed 64 B message on a fresh socket (TCP
//      connect + ZMTP hand-shake; with CURVE also the key exchange and the ZAP request).
//   2. Refusal: from connect() to the client's ZMQ_EVENT_HANDSHAKE_FAILED_AUTH for a valid key
//      that the service does not list (CURVE only).
//   3. Round trip of one frame of S bytes echoed by the peer, for S = 64 B .. 64 MiB: median
//      time and the effective rate 2 S / t (CURVE encrypts and authenticates every frame with
//      XSalsa20-Poly1305, once per direction).
// The peer is a forked process with a ROUTER bound at tcp://127.0.0.1 (CURVE: wire::ZapHandler
// admitting one key, as a service does); the client connects a DEALER.
// usage: bench_curve [--reps-scale 1] [--port 29700]
#include <sys/wait.h>
#include <unistd.h>
#include <zmq.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "armorflow/common/Memory.hpp"
#include "armorflow/wire/AccessLog.hpp"
#include "armorflow/wire/Curve.hpp"
#include "armorflow/wire/ZapHandler.hpp"

namespace wire = armorflow::wire;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// The echo peer: runs until it receives a 1-byte "q".
[[noreturn]] void peer(const std::string& ep, bool curve, const wire::CurveKeyPair& server,
                       const std::string& admitted) {
  zmq::context_t ctx(1);
  wire::AccessLog access("bench_peer", ep);
  std::unique_ptr<wire::ZapHandler> zap;
  if (curve)
    zap = std::make_unique<wire::ZapHandler>(
        ctx, std::vector<armorflow::AuthorisedKey>{{admitted, "client", 1}}, "<bench>", access);
  // ROUTER: replies go back to the connection that asked (a DEALER would round-robin them over
  // the clients of the connection test, some of them already closed).
  zmq::socket_t s(ctx, zmq::socket_type::router);
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::sndhwm, 4);
  s.set(zmq::sockopt::rcvhwm, 4);
  if (curve) {
    s.set(zmq::sockopt::curve_server, 1);
    s.set(zmq::sockopt::curve_secretkey, server.secretKey);
    s.set(zmq::sockopt::zap_domain, "armorflow");
  }
  s.bind(ep);
  while (true) {
    zmq::message_t id, m;
    if (!s.recv(id)) continue;
    (void)s.recv(m);
    if (m.size() == 1 && *m.data<char>() == 'q') break;
    s.send(id, zmq::send_flags::sndmore);
    s.send(m, zmq::send_flags::none);
  }
  s.close();
  zap.reset();
  std::_Exit(0);
}

zmq::socket_t client(zmq::context_t& ctx, bool curve, const wire::CurveKeyPair& server,
                     const wire::CurveKeyPair& me) {
  zmq::socket_t c(ctx, zmq::socket_type::dealer);
  c.set(zmq::sockopt::linger, 0);
  if (curve) {
    c.set(zmq::sockopt::curve_serverkey, server.publicKey);
    c.set(zmq::sockopt::curve_publickey, me.publicKey);
    c.set(zmq::sockopt::curve_secretkey, me.secretKey);
  }
  return c;
}

// connect() to the first HANDSHAKE_* event of a fresh client socket, ms.
double refusalMs(zmq::context_t& ctx, const std::string& ep, const wire::CurveKeyPair& server,
                 const wire::CurveKeyPair& me, int id, bool& refused) {
  zmq::socket_t c = client(ctx, true, server, me);
  const std::string mon = "inproc://bench-mon-" + std::to_string(id);
  zmq_socket_monitor(c.handle(), mon.c_str(),
                     ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_SUCCEEDED);
  zmq::socket_t m(ctx, zmq::socket_type::pair);
  m.connect(mon);
  const auto t0 = Clock::now();
  c.connect(ep);
  zmq::message_t ev, addr;
  (void)m.recv(ev);
  (void)m.recv(addr);
  const double ms = msSince(t0);
  std::uint16_t e = 0;
  std::memcpy(&e, ev.data(), sizeof e);
  refused = e == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH;
  zmq_socket_monitor(c.handle(), nullptr, 0);
  return ms;
}

}  // namespace

int main(int argc, char** argv) {
  double scale = 1;
  int port = 29700;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--reps-scale") scale = std::atof(argv[i + 1]);
    if (std::string(argv[i]) == "--port") port = std::atoi(argv[i + 1]);
  }
  armorflow::keepFreedMemoryForReuse();  // as the services do (inherited by the forked peer)
  if (!wire::curveAvailable()) {
    std::fprintf(stderr, "this libzmq has no CURVE\n");
    return 2;
  }
  const wire::CurveKeyPair server = wire::generateCurveKeyPair(), me = wire::generateCurveKeyPair(),
                           stranger = wire::generateCurveKeyPair();
  const std::vector<std::size_t> sizes = {64, 64u << 10, 1u << 20, 16u << 20, 64u << 20};
  std::printf("bench_curve: tcp://127.0.0.1, medians; rate = 2 S / round trip (1 GB = 1e9 B)\n");
  std::printf("%-8s %12s %14s", "mode", "connect ms", "refusal ms");
  for (auto s : sizes) std::printf(" %16s", (std::to_string(s) + " B ms (GB/s)").c_str());
  std::printf("\n");
  std::fflush(stdout);
  for (const bool curve : {false, true}) {
    const std::string ep = "tcp://127.0.0.1:" + std::to_string(port + (curve ? 1 : 0));
    const pid_t pid = ::fork();
    if (pid == 0) peer(ep, curve, server, me.publicKey);
    zmq::context_t ctx(1);
    // 1. connection to first reply
    std::vector<double> connect;
    const int nConnect = std::max(3, static_cast<int>(20 * scale));
    std::string small(64, 'x');
    for (int i = 0; i < nConnect; ++i) {
      zmq::socket_t c = client(ctx, curve, server, me);
      const auto t0 = Clock::now();
      c.connect(ep);
      c.send(zmq::buffer(small), zmq::send_flags::none);
      zmq::message_t r;
      (void)c.recv(r);
      connect.push_back(msSince(t0));
    }
    // 2. refusal
    double refusal = -1;
    if (curve) {
      std::vector<double> v;
      for (int i = 0; i < nConnect; ++i) {
        bool refused = false;
        const double ms = refusalMs(ctx, ep, server, stranger, i, refused);
        if (refused) v.push_back(ms);
      }
      refusal = v.empty() ? -1 : median(v);
    }
    std::printf("%-8s %12.3f %14s", curve ? "CURVE" : "plain", median(connect),
                curve ? std::to_string(refusal).substr(0, 6).c_str() : "-");
    // 3. round trips
    zmq::socket_t c = client(ctx, curve, server, me);
    c.connect(ep);
    for (const auto size : sizes) {
      std::string payload(size, 'p');
      const int reps = std::max(3, static_cast<int>(scale * (size <= (1u << 20) ? 50 : 8)));
      std::vector<double> rt;
      for (int i = 0; i < reps + 1; ++i) {
        const auto t0 = Clock::now();
        c.send(zmq::buffer(payload), zmq::send_flags::none);
        zmq::message_t r;
        (void)c.recv(r);
        if (i > 0) rt.push_back(msSince(t0));  // the first one includes the connection
      }
      const double ms = median(rt);
      std::printf(" %8.3f (%5.2f)", ms, 2.0 * static_cast<double>(size) / (ms * 1e-3) / 1e9);
    }
    std::printf("\n");
    std::fflush(stdout);
    c.send(zmq::str_buffer("q"), zmq::send_flags::none);
    int st = 0;
    ::waitpid(pid, &st, 0);
  }
  return 0;
}
