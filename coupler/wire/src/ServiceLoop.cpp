#include "armorflow/wire/ServiceLoop.hpp"

#include <condition_variable>
#include <functional>
#include <future>
#include <mutex>
#include <thread>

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

// One thread computes every request while the service loop keeps the heartbeats going. A thread
// per request (std::async) paid its start-up in every coupling step, and OpenMP keeps its thread
// team per calling thread, so a multi-threaded solver also built a new team each step.
class RequestWorker {
 public:
  RequestWorker() : thread_([this] { loop(); }) {}
  RequestWorker(const RequestWorker&) = delete;
  RequestWorker& operator=(const RequestWorker&) = delete;
  ~RequestWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }
  // One request at a time: the caller waits for the future before it submits the next.
  std::future<Message> submit(std::function<Message()> work) {
    std::packaged_task<Message()> task(std::move(work));
    auto result = task.get_future();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = std::move(task);
    }
    wake_.notify_one();
    return result;
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      wake_.wait(lock, [this] { return quit_ || task_.valid(); });
      if (!task_.valid()) return;  // quit and nothing left to do
      auto task = std::move(task_);
      task_ = std::packaged_task<Message()>();
      lock.unlock();
      task();  // an exception goes into the future
      lock.lock();
    }
  }
  std::mutex mutex_;
  std::condition_variable wake_;
  std::packaged_task<Message()> task_;
  bool quit_ = false;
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
  RequestWorker worker;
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

    // Compute the reply on the worker thread; keep heartbeats going meanwhile.
    auto work = worker.submit([&]() -> Message {
      Message reply;
      reply.header.step = m.header.step;
      reply.header.time = m.header.time;
      std::visit(
          [&](auto& b) {
            using T = std::decay_t<decltype(b)>;
            if constexpr (std::is_same_v<T, Hello>) {
              reply.body = handler.hello(b);
            } else if constexpr (std::is_same_v<T, RunSetup>) {
              SetupReply setup = handler.setup(b);
              checkFrameLimit(opt, b.grid.cellCount(), setup.particleCount);
              reply.body = std::move(setup);
              ch.setGrid(b.grid);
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
      return reply;
    });
    const auto started = std::chrono::steady_clock::now();
    while (work.wait_for(opt.heartbeatInterval) != std::future_status::ready) {
      Message hb;
      hb.header.step = step;
      hb.header.time = time;
      hb.body = Heartbeat{std::chrono::duration<double>(std::chrono::steady_clock::now() - started)
                              .count()};
      ch.send(std::move(hb));
    }
    try {
      Message reply = work.get();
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
