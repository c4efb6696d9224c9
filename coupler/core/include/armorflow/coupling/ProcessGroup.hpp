#pragma once
// The coupler's child processes (POSIX): each started in its own process group (so a terminal's
// Ctrl-C reaches only the coupler, which then stops them in order), with its output into its
// own log file, and with PR_SET_PDEATHSIG so no child outlives a killed coupler. stopAll()
// escalates SIGTERM -> SIGKILL and reaps every child: no orphan is left in any case.
#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace armorflow::coupling {

struct ChildProcess {
  std::string name;
  pid_t pid = -1;
  std::string logFile;
  bool reaped = false;
  int status = 0;
  bool signalled = false;  // stopAll sent it SIGTERM or SIGKILL
};

class ProcessGroup {
 public:
  ProcessGroup() = default;
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  // Starts argv[0] (looked up in PATH if it has no '/'); stdout and stderr go to logFile.
  std::size_t launch(const std::string& name, const std::vector<std::string>& argv,
                     const std::string& logFile);
  // Nothing if the child runs; otherwise "exited with code N" / "was killed by signal 9 (KILL)".
  std::optional<std::string> deathOf(std::size_t index);
  const ChildProcess& child(std::size_t index) const { return children_[index]; }
  std::size_t size() const { return children_.size(); }
  // Waits up to `grace` for every child to exit by itself, then SIGTERM (+SIGCONT), then SIGKILL.
  void stopAll(std::chrono::milliseconds grace);
  // Exit codes of the children after stopAll (-signal for a signal).
  std::vector<int> exitCodes() const;
  // After stopAll: the first child that ended badly by itself (a nonzero exit code, or a signal
  // stopAll did not send: a crash, or a sanitizer report when it exits), with its pid, status and
  // log file; nothing when every child exited with code 0 or was stopped by stopAll.
  std::optional<std::string> failedChild() const;

 private:
  void reap(ChildProcess& c, bool block);
  std::vector<ChildProcess> children_;
};

// Describes a wait status: "exited with code 3", "was killed by signal 9 (Killed)".
std::string describeStatus(int status);

}  // namespace armorflow::coupling
