#pragma once
// The service side of the protocol: binds the endpoint, answers the coupler's requests in the
// order the protocol allows (a checked state machine), keeps sending heartbeats while a request
// is being computed (the computation runs on the calling thread, which owns the socket; a
// heartbeat thread sends on it only while a request is computed), and turns exceptions into Error
// messages. A solver service implements SolverHandler.
#include <atomic>
#include <chrono>
#include <string>
#include <vector>

#include "armorflow/common/CurveKeyFile.hpp"
#include "armorflow/wire/AccessLog.hpp"
#include "armorflow/wire/Curve.hpp"
#include "armorflow/wire/Messages.hpp"

namespace armorflow::wire {

class SolverHandler {
 public:
  virtual ~SolverHandler() = default;
  virtual HelloReply hello(const Hello& h) = 0;
  virtual SetupReply setup(const RunSetup& s) = 0;
  virtual void timeStep(const TimeStep& t) = 0;
  virtual AdvanceReply advance(const Advance& a, const Header& h) = 0;
  virtual OutputReply output(const OutputRequest& r) = 0;
  virtual CheckpointReply checkpoint(const CheckpointRequest& r) = 0;
  virtual void restart(const RestartRequest& r) = 0;
};

struct ServiceOptions {
  std::string endpoint;            // tcp://HOST:PORT or ipc://PATH to bind
  Role role = Role::Unspecified;
  std::string name = "service";    // for log lines and Error.origin
  std::chrono::milliseconds heartbeatInterval{250};  // until RunSetup gives the coupler's
  // After the hand-shake: exit if the coupler sends nothing for this long (it died).
  std::chrono::milliseconds idleTimeout{30000};
  std::int64_t maxMessageBytes = 1LL << 31;
  const std::atomic<bool>* stop = nullptr;  // set by a signal handler
  // CURVE (docs/security.md): the service is the CURVE server and admits only `authorisedKeys`.
  // Without it, a non-loopback endpoint is refused unless allowPlainRemote.
  CurveOptions curve;
  std::vector<AuthorisedKey> authorisedKeys;
  std::string authorisedKeysFile;  // named in the log
  bool allowPlainRemote = false;
  AccessLog* access = nullptr;  // optional: receives the admissions and refusals (tests)
};

// Protocol states of a service (docs/protocol.md).
enum class ServiceState { AwaitHello, AwaitSetup, AwaitTimeStep, Running, Finished };
const char* serviceStateName(ServiceState s);

// Runs until Shutdown, idle timeout or stop. Returns the process exit code.
int runService(const ServiceOptions& opt, SolverHandler& handler);

}  // namespace armorflow::wire
