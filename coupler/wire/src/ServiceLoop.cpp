#include "armorflow/wire/ServiceLoop.hpp"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "armorflow/common/Endpoint.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/wire/Channel.hpp"
#include "armorflow/wire/MessageLimit.hpp"
#include "armorflow/wire/ZapHandler.hpp"

namespace armorflow::wire {

const char* serviceStateName(ServiceState s) {
  switch (s) {
    case ServiceState::AwaitHello: return "awaiting Hello";
    case ServiceState::AwaitSetup: return "awaiting RunSetup";
    case ServiceState::AwaitTimeStep: return "awaiting TimeStep or RestartRequest";
    case ServiceState::Running: return "running";
    case ServiceState::Finished: return "finished";
  }
  return "?";
}

namespace {

// The request is computed on the thread that owns the socket, and a second thread sends the
// heartbeats meanwhile. A worker thread computing while this thread waited for it (as before)
// cost two thread wake-ups per request, the submit and the reply, on the coupling step's critical
// path: together 20-80 us on a VM whose idle core halts (a wake-up is an IPI through the
// hypervisor).
// One thread for every request also keeps OpenMP's thread team (it lives per calling thread). The
// socket changes hands only under the mutex (libzmq allows a socket to move between threads with a
// full memory barrier): the heartbeat thread sends only between begin() and end(), while the
// computing thread leaves the socket alone.
class Heartbeats {
 public:
  Heartbeats(Channel& ch, std::chrono::milliseconds interval)
      : ch_(ch),
        interval_(std::max(interval, std::chrono::milliseconds(1))),
        idleTick_(std::max(interval_ / 4, std::chrono::milliseconds(1))),
        thread_([this] { loop(); }) {}
  Heartbeats(const Heartbeats&) = delete;
  Heartbeats& operator=(const Heartbeats&) = delete;
  ~Heartbeats() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }

  // Heartbeats go out every interval while a Computing lives, the first one an interval after it
  // began. begin() does not wake the idle thread (that wake-up would be on the request's path):
  // the thread looks every quarter interval, so it sees a request before its first is due.
  class Computing {
   public:
    Computing(Heartbeats& h, std::uint64_t step, double time) : h_(h) { h_.begin(step, time); }
    ~Computing() { h_.end(); }
    Computing(const Computing&) = delete;
    Computing& operator=(const Computing&) = delete;

   private:
    Heartbeats& h_;
  };

  // The coupler's RunSetup.heartbeat_interval replaces the service's own (0: keep it).
  void setInterval(double seconds) {
    if (!(seconds > 0.0)) return;
    std::lock_guard<std::mutex> lock(mutex_);  // notified under it: the thread is waiting
    interval_ = std::max(std::chrono::duration_cast<std::chrono::milliseconds>(
                             std::chrono::duration<double>(seconds)),
                         std::chrono::milliseconds(1));
    idleTick_ = std::max(interval_ / 4, std::chrono::milliseconds(1));
    wake_.notify_one();  // from a wait of the old idle tick
  }

  // A heartbeat that could not be sent ends the service, as a failed send of its own would.
  void rethrowSendFailure() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (failure_) std::rethrow_exception(std::exchange(failure_, nullptr));
  }

 private:
  void begin(std::uint64_t step, double time) {
    std::lock_guard<std::mutex> lock(mutex_);
    computing_ = true;
    step_ = step;
    time_ = time;
    started_ = last_ = std::chrono::steady_clock::now();
  }
  void end() noexcept {
    std::lock_guard<std::mutex> lock(mutex_);  // waits for a heartbeat being sent
    computing_ = false;
  }
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!quit_) {
      if (!computing_ || failure_) {
        wake_.wait_for(lock, idleTick_);
        continue;
      }
      const auto due = last_ + interval_;
      if (std::chrono::steady_clock::now() < due) {
        wake_.wait_until(lock, due);
        continue;
      }
      const auto now = std::chrono::steady_clock::now();
      Message hb;
      hb.header.step = step_;
      hb.header.time = time_;
      hb.body = Heartbeat{std::chrono::duration<double>(now - started_).count()};
      try {
        ch_.send(std::move(hb));
      } catch (...) {
        failure_ = std::current_exception();
      }
      last_ = now;
    }
  }
  Channel& ch_;
  std::chrono::milliseconds interval_;
  std::chrono::milliseconds idleTick_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool quit_ = false;
  bool computing_ = false;
  std::uint64_t step_ = 0;
  double time_ = 0.0;
  std::chrono::steady_clock::time_point started_, last_;
  std::exception_ptr failure_;
  std::thread thread_;  // last: starts after the members it uses
};

// Which requests each state accepts (Shutdown is accepted in every state).
const char* allowedIn(ServiceState s) {
  switch (s) {
    case ServiceState::AwaitHello: return "Hello";
    case ServiceState::AwaitSetup: return "RunSetup";
    case ServiceState::AwaitTimeStep: return "TimeStep or RestartRequest";
    case ServiceState::Running:
      return "Advance, OutputRequest, CheckpointRequest, RestartRequest or TimeStep";
    default: return "nothing";
  }
}

bool accepted(ServiceState s, const Body& b) {
  if (std::holds_alternative<Shutdown>(b) || std::holds_alternative<Heartbeat>(b)) return true;
  switch (s) {
    case ServiceState::AwaitHello: return std::holds_alternative<Hello>(b);
    case ServiceState::AwaitSetup:
      return std::holds_alternative<RunSetup>(b) || std::holds_alternative<Hello>(b);
    case ServiceState::AwaitTimeStep:
      return std::holds_alternative<TimeStep>(b) || std::holds_alternative<RestartRequest>(b);
    case ServiceState::Running:
      return std::holds_alternative<Advance>(b) || std::holds_alternative<OutputRequest>(b) ||
             std::holds_alternative<CheckpointRequest>(b) ||
             std::holds_alternative<RestartRequest>(b) || std::holds_alternative<TimeStep>(b);
    default: return false;
  }
}

// ZMQ_MAXMSGSIZE was fixed at bind time; refuse a run whose frames would not fit it (rather than
// dropping the connection in the middle of the run).
void checkFrameLimit(const ServiceOptions& opt, std::uint64_t cells, std::uint64_t particles) {
  const std::uint64_t need = expectedFrameBytes(cells, particles);
  if (need > static_cast<std::uint64_t>(opt.maxMessageBytes))
    throw Error(ExitCode::Config,
                fmt() << opt.name << " accepts frames of at most " << opt.maxMessageBytes
                      << " bytes (--max-message-bytes) but this run (" << cells << " cells, "
                      << particles << " particles) may send frames of up to " << need
                      << " bytes: start it with --max-message-bytes " << frameLimit(cells, particles)
                      << " (the coupler passes coupling.max_message_bytes to the services it launches)");
}

}  // namespace

int runService(const ServiceOptions& opt, SolverHandler& handler) {
  Logger log(opt.name);
  if (!opt.curve.enabled && !opt.allowPlainRemote && !isLoopbackEndpoint(opt.endpoint))
    throw configError("refusing to listen on " + opt.endpoint +
                      " without CURVE: it is not a loopback endpoint, so anyone who can reach it "
                      "could drive the solver and read its data. Give --curve-secret FILE and "
                      "--authorized-keys FILE (armorflow keygen, docs/security.md), or "
                      "--allow-plain-remote to accept that");
  zmq::context_t ctx(1);
  // CURVE: the ZAP handler is bound before the socket (libzmq admits everyone without one).
  std::unique_ptr<AccessLog> ownAccess;
  std::unique_ptr<ZapHandler> zap;
  AccessLog* access = opt.access;
  if (opt.curve.enabled) {
    requireCurve(opt.name);
    if (!access) access = (ownAccess = std::make_unique<AccessLog>(opt.name, opt.endpoint)).get();
    zap = std::make_unique<ZapHandler>(ctx, opt.authorisedKeys, opt.authorisedKeysFile, *access);
  }
  ChannelOptions co;
  co.self = opt.role;
  co.peerName = "coupler";
  co.maxMessageBytes = opt.maxMessageBytes;
  co.curve = opt.curve;
  co.curve.server = true;
  co.access = access;
  Channel ch(ctx, opt.endpoint, Channel::Mode::Bind, co);
  if (opt.curve.enabled)
    log.info(fmt() << "listening on " << opt.endpoint << " (CURVE, public key "
                   << opt.curve.publicKey << "; admits the " << opt.authorisedKeys.size()
                   << " keys of " << opt.authorisedKeysFile << ")");
  else
    log.info("listening on " + opt.endpoint);
  std::uint64_t received = 0;  // messages from the coupler (a refused client delivers none)

  ServiceState state = ServiceState::AwaitHello;
  Heartbeats heartbeats(ch, opt.heartbeatInterval);
  auto lastHeard = std::chrono::steady_clock::now();
  std::uint64_t step = 0;
  double time = 0.0;

  auto sendError = [&](ExitCode code, const std::string& text) {
    Message e;
    e.header.step = step;
    e.header.time = time;
    e.body = ErrorMsg{static_cast<std::uint32_t>(code), text, opt.name};
    ch.send(std::move(e));
  };

  while (state != ServiceState::Finished) {
    if (opt.stop && opt.stop->load()) {
      log.info(fmt() << "stopped by signal after " << received << " messages received");
      return static_cast<int>(ExitCode::Interrupted);
    }
    std::optional<Message> in;
    try {
      in = ch.receive(std::chrono::milliseconds(200));
    } catch (const Error& e) {
      log.error(e.what());
      sendError(e.code(), e.what());
      if (state == ServiceState::AwaitHello) continue;  // a stray peer: keep waiting
      return static_cast<int>(e.code());
    }
    const auto now = std::chrono::steady_clock::now();
    if (!in) {
      if (state != ServiceState::AwaitHello && now - lastHeard > opt.idleTimeout) {
        log.error("no message from the coupler for " +
                  std::to_string(static_cast<double>(opt.idleTimeout.count()) / 1000.0) + " s: it is gone; exiting");
        return static_cast<int>(ExitCode::Timeout);
      }
      continue;
    }
    lastHeard = now;
    ++received;
    Message& m = *in;
    if (std::holds_alternative<Heartbeat>(m.body)) continue;
    if (!accepted(state, m.body)) {
      const std::string text = fmt() << "protocol order violated: " << opt.name << " is "
                                     << serviceStateName(state) << " and expected "
                                     << allowedIn(state) << ", received " << kindName(m.body);
      log.error(text);
      sendError(ExitCode::Peer, text);
      continue;
    }
    if (std::holds_alternative<Shutdown>(m.body)) {
      log.info(fmt() << "shutdown: " << std::get<Shutdown>(m.body).reason << " (" << received
                     << " messages received)");
      Message ack;
      ack.header = m.header;
      ack.body = Ack{};
      ch.send(std::move(ack));
      state = ServiceState::Finished;
      break;
    }
    step = m.header.step;
    time = m.header.time;

    // Compute the reply on this thread; the heartbeat thread keeps the coupler informed.
    Message reply;
    reply.header.step = m.header.step;
    reply.header.time = m.header.time;
    std::optional<GridSpec> grid;  // set on the channel once the socket is this thread's again
    double heartbeatInterval = 0;  // RunSetup's, s
    std::exception_ptr failure;
    {
      Heartbeats::Computing computing(heartbeats, step, time);
      try {
        std::visit(
            [&](auto& b) {
              using T = std::decay_t<decltype(b)>;
              if constexpr (std::is_same_v<T, Hello>) {
                reply.body = handler.hello(b);
              } else if constexpr (std::is_same_v<T, RunSetup>) {
                SetupReply setup = handler.setup(b);
                checkFrameLimit(opt, b.grid.cellCount(), setup.particleCount);
                reply.body = std::move(setup);
                grid = b.grid;
                heartbeatInterval = b.heartbeatInterval;
              } else if constexpr (std::is_same_v<T, TimeStep>) {
                handler.timeStep(b);
                reply.body = Ack{};
              } else if constexpr (std::is_same_v<T, Advance>) {
                AdvanceReply r = handler.advance(b, m.header);
                reply.header.time = r.reachedTime;
                reply.body = std::move(r);
              } else if constexpr (std::is_same_v<T, OutputRequest>) {
                reply.body = handler.output(b);
              } else if constexpr (std::is_same_v<T, CheckpointRequest>) {
                reply.body = handler.checkpoint(b);
              } else if constexpr (std::is_same_v<T, RestartRequest>) {
                handler.restart(b);
                reply.body = Ack{};
              }
            },
            m.body);
      } catch (...) {
        failure = std::current_exception();
      }
    }
    heartbeats.rethrowSendFailure();
    try {
      if (failure) std::rethrow_exception(failure);
      if (grid) ch.setGrid(*grid);
      heartbeats.setInterval(heartbeatInterval);
      const bool wasHello = std::holds_alternative<Hello>(m.body);
      const bool wasSetup = std::holds_alternative<RunSetup>(m.body);
      const bool wasStep = std::holds_alternative<TimeStep>(m.body) ||
                           std::holds_alternative<RestartRequest>(m.body);
      ch.send(std::move(reply));
      if (wasHello) state = ServiceState::AwaitSetup;
      if (wasSetup) state = ServiceState::AwaitTimeStep;
      if (wasStep && state == ServiceState::AwaitTimeStep &&
          std::holds_alternative<TimeStep>(m.body))
        state = ServiceState::Running;
    } catch (const Error& e) {
      log.error(e.what());
      sendError(e.code(), e.what());
    } catch (const std::exception& e) {
      log.error(std::string("internal error: ") + e.what());
      sendError(ExitCode::Internal, std::string("internal error in ") + opt.name + ": " + e.what());
    }
  }
  // Give the last reply time to leave before the context closes.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return 0;
}

}  // namespace armorflow::wire
