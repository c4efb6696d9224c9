#pragma once
// Error levels (see CONVENTIONS): invariant violations assert; user, config, peer and numerical
// errors throw armorflow::Error, whose message names the file / key / peer, the value and what
// was expected; warnings are logged and counted (Log.hpp). Libraries never call exit().
#include <stdexcept>
#include <string>

namespace armorflow {

// Exit codes of the executables (documented in README.md and docs/coupler.md).
enum class ExitCode : int {
  Ok = 0,
  Usage = 1,          // bad command line
  Config = 2,         // configuration refused by validation
  Peer = 3,           // protocol violation, malformed/oversized/out-of-order message, version
  ChildFailed = 4,    // a process of the group crashed or exited early
  Timeout = 5,        // no heartbeat / reply within the configured timeout
  Numerical = 6,      // NaN/Inf, unstable step, invalid porosity
  Io = 7,             // output could not be written / input file unreadable
  Internal = 8,       // unexpected exception (a bug)
  Interrupted = 130,  // SIGINT / SIGTERM
};

class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const noexcept { return code_; }

 private:
  ExitCode code_;
};

// Convenience constructors for the common categories.
inline Error configError(const std::string& m) { return Error(ExitCode::Config, m); }
inline Error peerError(const std::string& m) { return Error(ExitCode::Peer, m); }
inline Error numericalError(const std::string& m) { return Error(ExitCode::Numerical, m); }
inline Error ioError(const std::string& m) { return Error(ExitCode::Io, m); }

}  // namespace armorflow
