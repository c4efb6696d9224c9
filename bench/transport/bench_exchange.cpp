// bench_exchange: what one coupling exchange costs over armorflow::wire, side by side with the
// ZeroMQ floor and a memcpy of the same bytes, all measured in one run (the machine is shared and
// noisy, so only ratios within a run are compared).
//
//  1. Exchange: the coupler sends Advance{ParticleData} (porosity + solid velocity on a grid of
//     ~n/4 cells, plus the particle arrays) to a peer in a separate (forked) process, which decodes
//     it and answers AdvanceReply{ForceData} for the same n particles. Real wire::Channel on both
//     ends (DEALER/DEALER, the peer binds, the coupler connects), real encode/decode, for
//     n = 1e3 .. 1e6 over tcp://127.0.0.1 and ipc://. Median and p90 round trip, bytes moved
//     (request + reply frames), effective GB/s and the ratio to a memcpy of the same bytes into a
//     preallocated, pre-touched buffer. Next to it: the in-process codec parts (message copy,
//     encode, decode) and the ZeroMQ floor (the same frames sent zero-copy from preallocated
//     buffers and received without decoding, by a plain DEALER peer).
//  2. Packed repeated double (wire::encodePackedDoubles/decodePackedDoubles) against a raw frame
//     (wire::encode/decode of one float64 array) for 1e6 doubles, against memcpy.
//  2b. The coupler's forward of the DEM's state (flume grid): decoded and encoded again against
//     kept as its checked frames and forwarded (wire::ParticleFrames), in-process.
//  3. Empty-message latency: Heartbeat round trip over the Channel, and a raw 64 B DEALER round
//     trip (to compare with the peer's pyzmq REQ/REP 64 B figure).
//  Context: first-touch fill of fresh vs warm 64 MiB (page-fault cost of this kind of VM).
//
// usage: bench_exchange [--sizes 1000,10000,100000,1000000] [--transports tcp,ipc]
//                       [--cpu-main 1] [--cpu-peer 0] (-1: no pinning) [--reps-scale 1]
//                       [--malloc keep|default]
//                       [--sections memory,packed,forward,latency,exchange]
//                       [--json FILE]
// --malloc keep (the default) calls mallopt(M_MMAP_MAX, 0) and mallopt(M_TRIM_THRESHOLD, 2 GiB)
// before anything is allocated, in this process and the forked peers: freed blocks stay mapped
// and are reused, so a steady exchange does not pay first-touch page faults for libzmq's receive
// buffers and the codec's fresh vectors (on this kind of VM a fresh page costs ~10-40 us).
// --malloc default leaves glibc's default (the coupler and the services keep freed memory as
// --malloc keep does: armorflow::keepFreedMemoryForReuse, common/Memory.hpp).
// Times in microseconds unless stated; 1 GB = 1e9 B.
#include <malloc.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zmq.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "armorflow/common/Error.hpp"
#include "armorflow/wire/Channel.hpp"
#include "armorflow/wire/Codec.hpp"
#include "armorflow/wire/Messages.hpp"

namespace wire = armorflow::wire;
using armorflow::GridSpec;
using armorflow::Vec3;
using Clock = std::chrono::steady_clock;

namespace {

double usSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

struct Stats {
  double median = 0, p90 = 0, min = 0;
  std::size_t n = 0;
};
Stats stats(std::vector<double> t) {
  Stats s;
  if (t.empty()) return s;
  std::sort(t.begin(), t.end());
  s.n = t.size();
  s.min = t.front();
  s.median = t.size() % 2 ? t[t.size() / 2] : 0.5 * (t[t.size() / 2 - 1] + t[t.size() / 2]);
  // nearest rank
  const auto k = static_cast<std::size_t>(std::ceil(0.9 * static_cast<double>(t.size())));
  s.p90 = t[std::max<std::size_t>(k, 1) - 1];
  return s;
}

// Runs f warm + reps times, returns the reps timings (us).
template <class F>
Stats timeIt(int reps, int warm, F&& f) {
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(reps));
  for (int i = 0; i < warm + reps; ++i) {
    const auto t0 = Clock::now();
    f();
    const double us = usSince(t0);
    if (i >= warm) t.push_back(us);
  }
  return stats(std::move(t));
}

void pin(int cpu) {
  if (cpu < 0) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (sched_setaffinity(0, sizeof(set), &set) != 0) std::perror("sched_setaffinity");
}

// Keeps the optimiser from dropping a copy whose result is unused.
void clobber(const void* p) { asm volatile("" : : "g"(p) : "memory"); }

// ------------------------------------------------------------------ the exchanged data
GridSpec gridFor(std::size_t particles) {
  const std::size_t cells = std::max<std::size_t>(1, particles / 4);
  const int nx = std::max(1, static_cast<int>(std::cbrt(static_cast<double>(cells))));
  const std::size_t layer = static_cast<std::size_t>(nx) * static_cast<std::size_t>(nx);
  GridSpec g;
  g.counts = {nx, nx, static_cast<int>((cells + layer - 1) / layer)};
  g.spacing = Vec3(0.02, 0.02, 0.02);  // m
  return g;
}

wire::ParticleData makeParticles(std::size_t n, const GridSpec& g) {
  wire::ParticleData p;
  const std::size_t cells = g.cellCount();
  p.porosity.resize(cells);
  p.solidVelocity.resize(cells);
  for (std::size_t c = 0; c < cells; ++c) {
    p.porosity[c] = 0.4 + 0.5 * static_cast<double>(c % 97) / 97.0;
    p.solidVelocity[c] = Vec3(1e-3, 0.0, -2e-3);
  }
  p.id.resize(n);
  p.position.resize(n);
  p.velocity.resize(n);
  p.angularVelocity.resize(n);
  p.volume.assign(n, 5.24e-7);  // m^3 (d = 0.01 m)
  p.diameter.assign(n, 0.01);   // m
  p.density.assign(n, 2650.0);  // kg/m^3
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = i + 1;
    p.position[i] = Vec3(0.001 * static_cast<double>(i % 100), 0.001 * static_cast<double>(i % 37),
                         0.0001 * static_cast<double>(i % 1000));
    p.velocity[i] = Vec3(0.01, 0.0, -0.02);
    p.angularVelocity[i] = Vec3(0.0, 0.5, 0.0);
  }
  return p;
}

wire::ForceData makeForces(const std::vector<std::uint64_t>& ids) {
  wire::ForceData f;
  const std::size_t n = ids.size();
  f.id = ids;
  for (auto* v : {&f.total, &f.drag, &f.pressureGradient, &f.buoyancy, &f.extension, &f.torque})
    v->assign(n, Vec3(1e-4, -2e-4, 5e-3));  // N (torque N m)
  return f;
}

std::size_t frameBytes(const std::vector<zmq::message_t>& frames) {
  std::size_t b = 0;
  for (const auto& f : frames) b += f.size();
  return b;
}

// ------------------------------------------------------------------ peer processes
// Wire peer: a Channel that binds (as a service does), answers RunSetup with Ack (and learns the
// grid, so cell arrays are checked against it), Advance{particles} with AdvanceReply{forces},
// Heartbeat with Heartbeat; exits on Shutdown or when the parent is gone.
[[noreturn]] void wirePeer(const std::string& endpoint, int fd) {
  int rc = 0;
  try {
    zmq::context_t ctx(1);
    wire::ChannelOptions o;
    o.self = wire::Role::Cfd;
    o.peerName = "bench coupler";
    o.maxMessageBytes = 1LL << 31;
    wire::Channel ch(ctx, endpoint, wire::Channel::Mode::Bind, o);
    const std::string ep = ch.socket().get(zmq::sockopt::last_endpoint) + "\n";
    if (write(fd, ep.data(), ep.size()) < 0) std::_Exit(3);
    close(fd);
    // The reply arrays are the solver's own state: built once per particle count and copied
    // into each reply (as a service that keeps its state does).
    std::map<std::size_t, wire::ForceData> forces;
    const pid_t parent = getppid();
    while (true) {
      auto m = ch.receive(std::chrono::milliseconds(1000));
      if (!m) {
        if (getppid() != parent) break;
        continue;
      }
      if (auto* s = std::get_if<wire::RunSetup>(&m->body)) {
        ch.setGrid(s->grid);
        ch.send(wire::Message{m->header, wire::Ack{}});
      } else if (auto* a = std::get_if<wire::Advance>(&m->body)) {
        if (!a->particles) throw armorflow::Error(armorflow::ExitCode::Internal, "no particles");
        auto it = forces.find(a->particles->size());
        if (it == forces.end())
          it = forces.emplace(a->particles->size(), makeForces(a->particles->id)).first;
        wire::AdvanceReply r;
        r.stage = a->stage;
        r.reachedTime = a->targetTime;
        r.forces = it->second;
        wire::Message out;
        out.header = m->header;
        out.header.time = a->targetTime;
        out.body = std::move(r);
        ch.send(std::move(out));
      } else if (std::holds_alternative<wire::Heartbeat>(m->body)) {
        ch.send(wire::Message{m->header, wire::Heartbeat{0.0}});
      } else if (std::holds_alternative<wire::Shutdown>(m->body)) {
        break;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wire peer: %s\n", e.what());
    rc = 1;
  }
  std::_Exit(rc);
}

// Raw peer: a plain DEALER that binds. A request is [control][frames...]; the control frame
// (>= 64 B) holds the count and sizes of the reply frames, which are sent zero-copy from buffers
// kept per size list. Count UINT64_MAX ends it. No protobuf, no copy: the ZeroMQ floor.
constexpr std::size_t kControlBytes = 64;
[[noreturn]] void rawPeer(const std::string& endpoint, int fd) {
  int rc = 0;
  try {
    zmq::context_t ctx(1);
    zmq::socket_t s(ctx, zmq::socket_type::dealer);
    s.set(zmq::sockopt::linger, 0);
    s.bind(endpoint);
    const std::string ep = s.get(zmq::sockopt::last_endpoint) + "\n";
    if (write(fd, ep.data(), ep.size()) < 0) std::_Exit(3);
    close(fd);
    std::map<std::vector<std::uint64_t>, std::vector<std::vector<char>>> replies;
    const pid_t parent = getppid();
    while (true) {
      zmq::pollitem_t item{s.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(1000));
      if (!(item.revents & ZMQ_POLLIN)) {
        if (getppid() != parent) break;
        continue;
      }
      std::vector<zmq::message_t> in;
      do {
        in.emplace_back();
        (void)s.recv(in.back());
      } while (in.back().more());
      std::uint64_t count = 0;
      std::memcpy(&count, in[0].data(), sizeof count);
      if (count == UINT64_MAX) break;
      std::vector<std::uint64_t> sizes(count);
      std::memcpy(sizes.data(), static_cast<const char*>(in[0].data()) + 8, 8 * count);
      auto it = replies.find(sizes);
      if (it == replies.end()) {
        std::vector<std::vector<char>> bufs;
        for (auto sz : sizes) bufs.emplace_back(sz, 'r');
        it = replies.emplace(sizes, std::move(bufs)).first;
      }
      for (std::size_t i = 0; i < count; ++i) {
        auto& b = it->second[i];
        zmq::message_t f(b.data(), b.size(), nullptr, nullptr);  // zero-copy, not freed
        (void)s.send(f, i + 1 < count ? zmq::send_flags::sndmore : zmq::send_flags::none);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "raw peer: %s\n", e.what());
    rc = 1;
  }
  std::_Exit(rc);
}

struct Child {
  pid_t pid = -1;
  std::string endpoint;  // as bound (tcp port resolved)
};

Child spawn(bool raw, const std::string& endpoint, int cpu) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    close(fds[0]);
    pin(cpu);
    if (raw) rawPeer(endpoint, fds[1]);
    wirePeer(endpoint, fds[1]);
  }
  close(fds[1]);
  std::string ep;
  char c;
  while (read(fds[0], &c, 1) == 1 && c != '\n') ep += c;
  close(fds[0]);
  if (ep.empty()) throw std::runtime_error("peer for " + endpoint + " did not start");
  return {pid, ep};
}

// ------------------------------------------------------------------ coupler side helpers
wire::Message awaitReply(wire::Channel& ch) {
  for (int i = 0; i < 60; ++i) {
    if (auto m = ch.receive(std::chrono::milliseconds(1000))) return std::move(*m);
    if (ch.peerLost()) break;
  }
  throw std::runtime_error("no reply from the peer at " + ch.endpoint());
}

// Sends frames zero-copy from the given buffers (they outlive the round trip) after a control
// frame asking for `reply` sizes, and receives the reply frames without looking at them.
struct RawLink {
  zmq::socket_t s;
  RawLink(zmq::context_t& ctx, const std::string& ep) : s(ctx, zmq::socket_type::dealer) {
    s.set(zmq::sockopt::linger, 0);
    s.connect(ep);
  }
  void roundTrip(const std::vector<char>& control, const std::vector<zmq::message_t>& frames,
                 std::vector<zmq::message_t>& in) {
    zmq::message_t c(const_cast<char*>(control.data()), control.size(), nullptr, nullptr);
    (void)s.send(c, frames.empty() ? zmq::send_flags::none : zmq::send_flags::sndmore);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      zmq::message_t f(const_cast<void*>(frames[i].data()), frames[i].size(), nullptr, nullptr);
      (void)s.send(f, i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
    in.clear();
    do {
      in.emplace_back();
      (void)s.recv(in.back());
    } while (in.back().more());
  }
};

std::vector<char> controlFrame(const std::vector<std::uint64_t>& replySizes) {
  std::vector<char> c(std::max(kControlBytes, 8 * (replySizes.size() + 1)), 0);
  const std::uint64_t n = replySizes.size();
  std::memcpy(c.data(), &n, 8);
  if (n) std::memcpy(c.data() + 8, replySizes.data(), 8 * n);
  return c;
}

// Median memcpy of `bytes` into a preallocated, pre-touched buffer (us).
Stats memcpyTime(std::size_t bytes, int reps) {
  std::vector<char> src(bytes, 's'), dst(bytes, 'd');
  return timeIt(reps, 3, [&] {
    std::memcpy(dst.data(), src.data(), bytes);
    clobber(dst.data());
  });
}

double gbps(std::size_t bytes, double us) {
  return us > 0 ? static_cast<double>(bytes) / us / 1e3 : 0;
}

int repsFor(std::size_t n, double scale) {
  const int base = n <= 1000 ? 1000 : n <= 10000 ? 300 : n <= 100000 ? 60 : 20;
  return std::max(20, static_cast<int>(base * scale));
}

struct Options {
  std::vector<std::size_t> sizes{1000, 10000, 100000, 1000000};
  std::vector<std::string> transports{"tcp", "ipc"};
  int cpuMain = 1, cpuPeer = 0;
  double repsScale = 1.0;
  bool keepMemory = true;
  std::vector<std::string> sections{"memory", "packed", "forward", "latency", "exchange"};
  std::string json;
  bool has(const std::string& sec) const {
    return std::find(sections.begin(), sections.end(), sec) != sections.end();
  }
};

Options parse(int argc, char** argv) {
  Options o;
  auto list = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    for (std::string x; std::getline(ss, x, ',');)
      if (!x.empty()) v.push_back(x);
    return v;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--sizes") {
      o.sizes.clear();
      for (const auto& x : list(next())) o.sizes.push_back(static_cast<std::size_t>(std::stod(x)));
    } else if (a == "--transports") {
      o.transports = list(next());
    } else if (a == "--cpu-main") {
      o.cpuMain = std::stoi(next());
    } else if (a == "--cpu-peer") {
      o.cpuPeer = std::stoi(next());
    } else if (a == "--reps-scale") {
      o.repsScale = std::stod(next());
    } else if (a == "--malloc") {
      const std::string v = next();
      if (v != "keep" && v != "default")
        throw std::runtime_error("--malloc is '" + v + "', expected keep or default");
      o.keepMemory = v == "keep";
    } else if (a == "--sections") {
      o.sections = list(next());
    } else if (a == "--json") {
      o.json = next();
    } else {
      throw std::runtime_error("unknown option '" + a +
                               "' (valid: --sizes --transports --cpu-main --cpu-peer "
                               "--reps-scale --malloc --sections --json)");
    }
  }
  for (const auto& t : o.transports)
    if (t != "tcp" && t != "ipc")
      throw std::runtime_error("unknown transport '" + t + "' (valid: tcp, ipc)");
  return o;
}

// Minimal JSON writer for run.sh: flat "key": number pairs.
struct Json {
  std::vector<std::pair<std::string, double>> kv;
  void put(const std::string& k, double v) { kv.emplace_back(k, v); }
  void write(const std::string& path) const {
    if (path.empty()) return;
    std::ofstream f(path);
    f << "{\n";
    for (std::size_t i = 0; i < kv.size(); ++i)
      f << "  \"" << kv[i].first << "\": " << kv[i].second << (i + 1 < kv.size() ? ",\n" : "\n");
    f << "}\n";
  }
};

struct ExchangeRow {
  std::string transport;
  std::size_t n = 0, cells = 0, reqBytes = 0, repBytes = 0;
  Stats wireRtt, rawRtt, memcpy;
  double copyReq = 0, encReq = 0, decReq = 0, copyRep = 0, encRep = 0, decRep = 0;
  // A reply built from a solver's own arrays and sent: copied into the message, then encoded as
  // const (copied again into the frames) or given up (encode(Message&&): the buffers become the
  // frames).
  double copyEncRep = 0, copyGiveRep = 0;
};

}  // namespace

int main(int argc, char** argv) try {
  const Options opt = parse(argc, argv);
  if (opt.keepMemory) {  // inherited by the forked peers
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, INT32_MAX);
  }
  const auto tmp = std::filesystem::temp_directory_path() /
                   ("armorflow-bench-exchange-" + std::to_string(getpid()));
  std::filesystem::create_directories(tmp);

  // Fork every peer before this process creates a ZeroMQ context (no fork with live I/O threads).
  // (None without a section that talks to them: a peer that never hears a request would never
  // hear its Shutdown either.)
  std::map<std::string, Child> wirePeers, rawPeers;
  const bool peers = opt.has("latency") || opt.has("exchange");
  for (const auto& t : peers ? opt.transports : std::vector<std::string>{}) {
    const std::string w = t == "tcp" ? "tcp://127.0.0.1:*" : "ipc://" + (tmp / "wire").string();
    const std::string r = t == "tcp" ? "tcp://127.0.0.1:*" : "ipc://" + (tmp / "raw").string();
    wirePeers[t] = spawn(false, w, opt.cpuPeer);
    rawPeers[t] = spawn(true, r, opt.cpuPeer);
  }
  pin(opt.cpuMain);
  Json js;

  std::printf(
      "# bench_exchange (armorflow::wire, ZeroMQ %d.%d.%d); main cpu %d, peer cpu %d; malloc %s\n",
      ZMQ_VERSION_MAJOR, ZMQ_VERSION_MINOR, ZMQ_VERSION_PATCH, opt.cpuMain, opt.cpuPeer,
      opt.keepMemory ? "keep (M_MMAP_MAX 0, M_TRIM_THRESHOLD 2 GiB)" : "glibc default");
  js.put("malloc_keep", opt.keepMemory ? 1 : 0);

  // ---------------------------------------------------------------- context: memory
  if (opt.has("memory")) {
    const std::size_t b = 64u << 20;
    std::vector<double> fresh, warm;
    for (int r = 0; r < 5; ++r) {
      // Fresh pages straight from the kernel (malloc may reuse blocks under --malloc keep).
      void* m = mmap(nullptr, b, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (m == MAP_FAILED) throw std::runtime_error("mmap failed");
      auto* p = static_cast<char*>(m);
      auto t0 = Clock::now();
      std::memset(p, 1, b);
      clobber(p);
      fresh.push_back(usSince(t0));
      t0 = Clock::now();
      std::memset(p, 2, b);
      clobber(p);
      warm.push_back(usSince(t0));
      munmap(m, b);
    }
    const Stats mc = memcpyTime(b, 11);
    const double f = gbps(b, stats(fresh).median), w = gbps(b, stats(warm).median);
    std::printf("\n## Memory (64 MiB, single core)\n\n| what | GB/s (median) |\n|---|---|\n");
    std::printf("| memcpy, preallocated and pre-touched | %.1f |\n", gbps(b, mc.median));
    std::printf("| memset of fresh mmap pages (first touch, page faults) | %.2f |\n", f);
    std::printf("| memset of the same block again (warm) | %.1f |\n", w);
    js.put("memcpy_64MiB_GBps", gbps(b, mc.median));
    js.put("first_touch_64MiB_GBps", f);
    js.put("warm_fill_64MiB_GBps", w);
  }

  // ---------------------------------------------------------------- packed vs raw, 1e6 doubles
  if (opt.has("packed")) {
    const std::size_t n = 1'000'000, bytes = n * sizeof(double);
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = 1.0 + 1e-6 * static_cast<double>(i);
    const int reps = std::max(11, static_cast<int>(21 * opt.repsScale));
    std::string packed;
    const Stats pe = timeIt(reps, 2, [&] { packed = wire::encodePackedDoubles(v); });
    std::vector<double> back;
    const Stats pd = timeIt(reps, 2, [&] { back = wire::decodePackedDoubles(packed); });
    if (back != v) throw std::runtime_error("packed round trip changed the values");

    wire::OutputReply out;
    armorflow::NamedArray a;
    a.name = "x";
    a.unit = "1";
    a.shape = {n};
    a.values = v;
    out.arrays.push_back(std::move(a));
    const wire::Message m{wire::Header{}, std::move(out)};
    std::vector<zmq::message_t> frames;
    const Stats re = timeIt(reps, 2, [&] { frames = wire::encode(m); });
    wire::DecodeContext dctx;
    wire::Message dm;
    const Stats rd = timeIt(reps, 2, [&] { dm = wire::decode(frames, dctx); });
    if (std::get<wire::OutputReply>(dm.body).arrays.at(0).values != v)
      throw std::runtime_error("raw round trip changed the values");
    const Stats mc = memcpyTime(bytes, reps);

    std::printf(
        "\n## Packed repeated double vs raw frame, 1e6 doubles (8 MB payload)\n\n"
        "| step | median ms | p90 ms | GB/s | x memcpy |\n|---|---|---|---|---|\n");
    auto row = [&](const char* what, const Stats& s, const char* key) {
      std::printf("| %s | %.3f | %.3f | %.2f | %.1f |\n", what, s.median / 1e3, s.p90 / 1e3,
                  gbps(bytes, s.median), s.median / mc.median);
      js.put(std::string(key) + "_ms", s.median / 1e3);
      js.put(std::string(key) + "_GBps", gbps(bytes, s.median));
    };
    row("packed: encodePackedDoubles (fill + SerializeToString)", pe, "packed_encode");
    row("packed: decodePackedDoubles (ParseFromString + copy out)", pd, "packed_decode");
    row("raw: wire::encode (envelope + copy into frame)", re, "raw_encode");
    row("raw: wire::decode (copy out + finite check)", rd, "raw_decode");
    row("memcpy into preallocated buffer", mc, "memcpy_8MB");
    std::printf("\nwire bytes: packed %zu, raw frames %zu (envelope %zu)\n", packed.size(),
                frameBytes(frames), frames[0].size());
    std::printf("packed encode+decode / raw encode+decode = %.1f\n",
                (pe.median + pd.median) / (re.median + rd.median));

    // How wire::decode reads one [n, 3] float64 frame (Reader::vec3 in Codec.cpp): a zeroed
    // std::vector<double>, memcpy, finite check, then a second std::vector<Vec3> and a second
    // memcpy; against one copy straight into the std::vector<Vec3>. Fresh vectors each time,
    // as decode makes them. 1e6 rows = 24 MB.
    const std::size_t rows = 1'000'000, vb = rows * 3 * sizeof(double);
    zmq::message_t frame(vb);
    {
      auto* d = static_cast<double*>(frame.data());
      for (std::size_t i = 0; i < 3 * rows; ++i) d[i] = 1e-3 * static_cast<double>(i % 1000);
    }
    auto finite = [](const double* d, std::size_t k) {
      for (std::size_t i = 0; i < k; ++i)
        if (!std::isfinite(d[i])) throw std::runtime_error("non-finite");
    };
    const int vreps = std::max(11, reps / 2);
    const Stats twoCopies = timeIt(vreps, 2, [&] {
      std::vector<double> tmpd(frame.size() / sizeof(double));
      std::memcpy(tmpd.data(), frame.data(), frame.size());
      finite(tmpd.data(), tmpd.size());
      std::vector<Vec3> v3(tmpd.size() / 3);
      std::memcpy(v3[0].data(), tmpd.data(), tmpd.size() * sizeof(double));
      clobber(v3.data());
    });
    const Stats oneCopy = timeIt(vreps, 2, [&] {
      std::vector<Vec3> v3(frame.size() / (3 * sizeof(double)));
      std::memcpy(v3[0].data(), frame.data(), frame.size());
      finite(v3[0].data(), 3 * v3.size());
      clobber(v3.data());
    });
    const Stats vm = memcpyTime(vb, vreps);
    std::printf(
        "\n## Decoding one [1e6, 3] float64 frame (24 MB)\n\n| how | median ms | x memcpy |\n"
        "|---|---|---|\n");
    std::printf(
        "| as wire::decode does: vector<double> + copy + check + vector<Vec3> + copy | "
        "%.3f | %.1f |\n",
        twoCopies.median / 1e3, twoCopies.median / vm.median);
    std::printf("| one copy into vector<Vec3> + check | %.3f | %.1f |\n", oneCopy.median / 1e3,
                oneCopy.median / vm.median);
    std::printf("| memcpy into preallocated buffer | %.3f | 1.0 |\n", vm.median / 1e3);
    js.put("vec3_decode_two_copies_ms", twoCopies.median / 1e3);
    js.put("vec3_decode_one_copy_ms", oneCopy.median / 1e3);
    js.put("vec3_memcpy_ms", vm.median / 1e3);
  }

  // ---------------------------------------------------------------- the coupler's forward
  // What the coupler does with the DEM's state between the DEM's reply and the CFD's request:
  // decoded into a ParticleData and encoded again, against kept as its checked frames
  // (DecodeContext::keepParticleFrames) and forwarded. The flume's grid (55 x 20 x 20 cells)
  // with its 1:3 and 1:1 stones, and a grid 8x larger. Each repetition takes shared copies of
  // the received frames (a decode that keeps them moves them out).
  if (opt.has("forward")) {
    struct Case {
      const char* name;
      std::array<int, 3> counts;
      std::size_t stones;
    };
    const Case cases[] = {{"flume 1:3", {55, 20, 20}, 190},
                          {"flume 1:1", {55, 20, 20}, 245},
                          {"flume x8", {110, 40, 40}, 1960}};
    std::printf(
        "\n## The coupler's forward of the DEM's state: decode + encode of the arrays against the "
        "frames kept\n\n| case | cells | particles | MB | copy median ms | copy p90 ms | "
        "kept median ms | kept p90 ms | copy / kept |\n|---|---|---|---|---|---|---|---|---|\n");
    for (const Case& c : cases) {
      GridSpec g;
      g.counts = c.counts;
      g.spacing = Vec3(0.1, 0.0735, 0.065);
      wire::AdvanceReply dem;
      dem.stage = wire::Stage::TwoWay;
      dem.reachedTime = 1.0;
      dem.particles = makeParticles(c.stones, g);
      auto received = wire::encode(wire::Message{wire::Header{}, dem});
      auto fresh = [&] {
        std::vector<zmq::message_t> f(received.size());
        for (std::size_t i = 0; i < f.size(); ++i) f[i].copy(received[i]);
        return f;
      };
      const int reps = std::max(51, static_cast<int>(301 * opt.repsScale));
      std::size_t sink = 0;
      auto forward = [&](bool keep) {
        wire::DecodeContext dctx;
        dctx.peer = "dem_service";
        dctx.grid = g;
        dctx.keepParticleFrames = keep;
        return timeIt(reps, 5, [&] {
          auto in = fresh();
          wire::Message m = wire::decode(in, dctx);
          auto& r = std::get<wire::AdvanceReply>(m.body);
          wire::Advance toCfd{wire::Stage::TwoWay, 1.1,          1.0,          false,
                              std::nullopt,        std::nullopt, std::nullopt, std::nullopt,
                              std::nullopt,        std::nullopt};
          if (keep)
            toCfd.particleFrames = std::move(r.particleFrames);
          else
            toCfd.particles = std::move(r.particles);
          const auto out = wire::encode(wire::Message{wire::Header{}, std::move(toCfd)});
          sink += out.size();
          clobber(out.data());
        });
      };
      const Stats copy = forward(false), kept = forward(true);
      const double mb = static_cast<double>(frameBytes(received)) / 1e6;
      std::printf("| %s | %zu | %zu | %.2f | %.3f | %.3f | %.3f | %.3f | %.1f |\n", c.name,
                  g.cellCount(), c.stones, mb, copy.median / 1e3, copy.p90 / 1e3, kept.median / 1e3,
                  kept.p90 / 1e3, copy.median / kept.median);
      const std::string key =
          std::string("forward_") + std::to_string(g.cellCount()) + "_" + std::to_string(c.stones);
      js.put(key + "_copy_ms", copy.median / 1e3);
      js.put(key + "_kept_ms", kept.median / 1e3);
      if (sink == 0) std::printf("(no frames)\n");
    }
  }

  // ---------------------------------------------------------------- exchanges
  std::vector<ExchangeRow> rows;
  std::map<std::string, std::pair<Stats, Stats>> latency;  // transport -> (heartbeat, raw 64 B)
  zmq::context_t ctx(1);
  for (const auto& t : peers ? opt.transports : std::vector<std::string>{}) {
    wire::ChannelOptions co;
    co.self = wire::Role::Coupler;
    co.peerName = "bench peer (" + wirePeers[t].endpoint + ")";
    co.maxMessageBytes = 1LL << 31;
    wire::Channel ch(ctx, wirePeers[t].endpoint, wire::Channel::Mode::Connect, co);
    RawLink raw(ctx, rawPeers[t].endpoint);
    std::uint64_t step = 0;

    // Empty-message latency.
    std::vector<zmq::message_t> in;
    if (opt.has("latency")) {
      const int latReps = std::max(200, static_cast<int>(5000 * opt.repsScale));
      const wire::Message hb{wire::Header{}, wire::Heartbeat{0.0}};
      const Stats hbs = timeIt(latReps, 500, [&] {
        ch.send(hb);
        const auto r = awaitReply(ch);
        if (!wire::holds<wire::Heartbeat>(r)) throw std::runtime_error("expected a Heartbeat");
      });
      const auto ctl64 = controlFrame({64});
      const Stats raws = timeIt(latReps, 500, [&] { raw.roundTrip(ctl64, {}, in); });
      latency[t] = {hbs, raws};
    }

    for (const std::size_t n : opt.has("exchange") ? opt.sizes : std::vector<std::size_t>{}) {
      ExchangeRow row;
      row.transport = t;
      row.n = n;
      const GridSpec g = gridFor(n);
      row.cells = g.cellCount();
      wire::RunSetup setup;
      setup.grid = g;
      ch.send(wire::Message{wire::Header{}, setup});
      if (!wire::holds<wire::Ack>(awaitReply(ch))) throw std::runtime_error("expected an Ack");

      // The coupler keeps the DEM state and copies it into each Advance (Channel::send takes the
      // Message by value), as coupler/app's Conductor does.
      wire::Advance adv;
      adv.stage = wire::Stage::TwoWay;
      adv.targetTime = 1e-3;
      adv.particles = makeParticles(n, g);
      wire::Message req{wire::Header{}, std::move(adv)};
      req.header.time = 0.0;
      const int reps = repsFor(n, opt.repsScale);
      const int warm = n >= 1000000 ? 2 : std::max(3, reps / 10);

      row.wireRtt = timeIt(reps, warm, [&] {
        req.header.step = ++step;
        ch.send(req);
        const auto r = awaitReply(ch);
        const auto* ar = std::get_if<wire::AdvanceReply>(&r.body);
        if (!ar || !ar->forces || ar->forces->size() != n)
          throw std::runtime_error("expected an AdvanceReply with forces for every particle");
      });

      // In-process codec parts, on the same messages.
      wire::DecodeContext dctx;
      dctx.grid = g;
      auto reqFrames = wire::encode(req);
      wire::AdvanceReply rep;
      rep.stage = wire::Stage::TwoWay;
      rep.reachedTime = 1e-3;
      rep.forces = makeForces(std::get<wire::Advance>(req.body).particles->id);
      const wire::Message repMsg{wire::Header{}, std::move(rep)};
      auto repFrames = wire::encode(repMsg);
      row.reqBytes = frameBytes(reqFrames);
      row.repBytes = frameBytes(repFrames);
      const int creps = std::max(10, reps / 2);
      wire::Message sink;
      std::vector<zmq::message_t> fsink;
      row.copyReq = timeIt(creps, 1, [&] { sink = req; }).median;
      row.encReq = timeIt(creps, 1, [&] { fsink = wire::encode(req); }).median;
      row.decReq = timeIt(creps, 1, [&] { sink = wire::decode(reqFrames, dctx); }).median;
      row.copyRep = timeIt(creps, 1, [&] { sink = repMsg; }).median;
      row.encRep = timeIt(creps, 1, [&] { fsink = wire::encode(repMsg); }).median;
      row.decRep = timeIt(creps, 1, [&] { sink = wire::decode(repFrames, dctx); }).median;
      row.copyEncRep = timeIt(creps, 1, [&] {
                         wire::Message built = repMsg;
                         fsink = wire::encode(built);
                       }).median;
      row.copyGiveRep = timeIt(creps, 1, [&] {
                          wire::Message built = repMsg;
                          fsink = wire::encode(std::move(built));
                        }).median;
      sink = wire::Message{};
      fsink.clear();

      // ZeroMQ floor: the same frames, zero-copy from preallocated buffers, no decoding.
      std::vector<std::uint64_t> repSizes;
      for (const auto& f : repFrames) repSizes.push_back(f.size());
      const auto ctl = controlFrame(repSizes);
      // The floor needs fewer repetitions to be read next to the wire figure.
      const int rawReps = n >= 1000000 ? std::max(5, reps / 4) : reps;
      row.rawRtt = timeIt(rawReps, warm, [&] {
        raw.roundTrip(ctl, reqFrames, in);
        if (in.size() != repSizes.size()) throw std::runtime_error("raw reply has wrong frames");
      });
      in.clear();
      row.memcpy = memcpyTime(row.reqBytes + row.repBytes, std::max(21, reps));
      rows.push_back(row);
      std::fprintf(stderr, "done %s n=%zu: wire %.0f us, raw %.0f us\n", t.c_str(), n,
                   row.wireRtt.median, row.rawRtt.median);
    }
    ch.send(wire::Message{wire::Header{}, wire::Shutdown{"done"}});
    std::vector<char> quit(kControlBytes, 0);
    const std::uint64_t q = UINT64_MAX;
    std::memcpy(quit.data(), &q, sizeof q);
    zmq::message_t qm(quit.data(), quit.size());
    (void)raw.s.send(qm, zmq::send_flags::none);
  }

  if (!latency.empty())
    std::printf(
        "\n## Empty-message round trip (median us, p90)\n\n"
        "| transport | wire Heartbeat (Channel, encode/decode) | raw DEALER 64 B "
        "|\n|---|---|---|\n");
  for (const auto& [t, l] : latency) {
    std::printf("| %s | %.1f (%.1f) | %.1f (%.1f) |\n", t.c_str(), l.first.median, l.first.p90,
                l.second.median, l.second.p90);
    js.put("heartbeat_rtt_us_" + t, l.first.median);
    js.put("raw64_rtt_us_" + t, l.second.median);
  }

  if (!rows.empty())
    std::printf(
        "\n## Coupling exchange: Advance{ParticleData} -> AdvanceReply{ForceData}, separate "
        "process\n\n"
        "bytes = request + reply frames; GB/s = bytes / median round trip; x memcpy = median round "
        "trip / median memcpy of the same bytes (preallocated, pre-touched); raw = the same frames "
        "over a plain DEALER pair, zero-copy from preallocated buffers, not decoded.\n\n"
        "| transport | particles | cells | bytes (MB) | wire median ms | wire p90 ms | GB/s | x "
        "memcpy | raw median ms | raw GB/s | raw x memcpy | wire / raw | reps wire/raw |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    const std::size_t b = r.reqBytes + r.repBytes;
    std::printf(
        "| %s | %zu | %zu | %.3f | %.3f | %.3f | %.2f | %.0f | %.3f | %.2f | %.0f | %.2f | %zu/%zu "
        "|\n",
        r.transport.c_str(), r.n, r.cells, static_cast<double>(b) / 1e6, r.wireRtt.median / 1e3,
        r.wireRtt.p90 / 1e3, gbps(b, r.wireRtt.median), r.wireRtt.median / r.memcpy.median,
        r.rawRtt.median / 1e3, gbps(b, r.rawRtt.median), r.rawRtt.median / r.memcpy.median,
        r.wireRtt.median / r.rawRtt.median, r.wireRtt.n, r.rawRtt.n);
    const std::string k = r.transport + "_" + std::to_string(r.n);
    js.put("exchange_wire_ms_" + k, r.wireRtt.median / 1e3);
    js.put("exchange_wire_p90_ms_" + k, r.wireRtt.p90 / 1e3);
    js.put("exchange_raw_ms_" + k, r.rawRtt.median / 1e3);
    js.put("exchange_bytes_" + k, static_cast<double>(b));
    js.put("exchange_memcpy_ms_" + k, r.memcpy.median / 1e3);
  }

  if (!rows.empty())
    std::printf(
        "\n## Where the exchange time goes (in-process codec parts, median ms; the peer does the "
        "mirror image)\n\n"
        "copy = deep copy of the Message (Channel::send takes it by value), enc = wire::encode, "
        "dec "
        "= wire::decode; codec sum = all six; memcpy = of request + reply bytes.\n\n"
        "| transport | particles | copy req | enc req | dec req | copy rep | enc rep | dec rep | "
        "codec sum | codec sum x memcpy | wire - raw RTT |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    const double sum = r.copyReq + r.encReq + r.decReq + r.copyRep + r.encRep + r.decRep;
    std::printf("| %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.1f | %.3f |\n",
                r.transport.c_str(), r.n, r.copyReq / 1e3, r.encReq / 1e3, r.decReq / 1e3,
                r.copyRep / 1e3, r.encRep / 1e3, r.decRep / 1e3, sum / 1e3, sum / r.memcpy.median,
                (r.wireRtt.median - r.rawRtt.median) / 1e3);
    const std::string k = r.transport + "_" + std::to_string(r.n);
    js.put("codec_sum_ms_" + k, sum / 1e3);
  }
  if (!rows.empty())
    std::printf(
        "\n## A reply built from the solver's arrays: copied into the message, then encoded as "
        "const (a second copy into the frames) or given up (encode(Message&&), what Channel::send "
        "does: the buffers become the frames), median ms\n\n"
        "| transport | particles | copy + encode | copy + encode given up | ratio |\n"
        "|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    std::printf("| %s | %zu | %.3f | %.3f | %.2f |\n", r.transport.c_str(), r.n, r.copyEncRep / 1e3,
                r.copyGiveRep / 1e3, r.copyEncRep / r.copyGiveRep);
    const std::string k = r.transport + "_" + std::to_string(r.n);
    js.put("reply_copy_encode_ms_" + k, r.copyEncRep / 1e3);
    js.put("reply_copy_give_ms_" + k, r.copyGiveRep / 1e3);
  }

  for (auto& [t, c] : wirePeers) waitpid(c.pid, nullptr, 0);
  for (auto& [t, c] : rawPeers) waitpid(c.pid, nullptr, 0);
  std::filesystem::remove_all(tmp);
  js.write(opt.json);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_exchange: %s\n", e.what());
  return 1;
}
