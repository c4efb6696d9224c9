#include "armorflow/coupling/ProcessGroup.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "armorflow/common/Error.hpp"

namespace armorflow::coupling {

std::string describeStatus(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    return "was killed by signal " + std::to_string(s) + " (" + strsignal(s) + ")";
  }
  return "ended with status " + std::to_string(status);
}

ProcessGroup::~ProcessGroup() { stopAll(std::chrono::milliseconds(0)); }

std::size_t ProcessGroup::launch(const std::string& name, const std::vector<std::string>& argv,
                                 const std::string& logFile) {
  if (argv.empty()) throw Error(ExitCode::Internal, "empty command for " + name);
  const int fd = ::open(logFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw ioError("cannot create log file " + logFile + ": " + std::strerror(errno));
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd);
    throw Error(ExitCode::ChildFailed, "cannot fork for " + name + ": " + std::strerror(errno));
  }
  if (pid == 0) {
    // Child: own process group, die with the parent, output to the log.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    // Services share two cores with the coupler: OpenMP threads must yield while waiting
    // (spinning made 2 DEM threads 6x slower under load, bench/dem/README.md), unless set.
    ::setenv("OMP_WAIT_POLICY", "passive", 0);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::execvp(args[0], args.data());
    const std::string msg = std::string("cannot execute ") + args[0] + ": " + std::strerror(errno) + "\n";
    (void)!::write(STDERR_FILENO, msg.data(), msg.size());
    ::_exit(127);
  }
  ::close(fd);
  ::setpgid(pid, pid);
  children_.push_back({name, pid, logFile, false, 0});
  return children_.size() - 1;
}

void ProcessGroup::reap(ChildProcess& c, bool block) {
  if (c.reaped || c.pid <= 0) return;
  int status = 0;
  const pid_t r = ::waitpid(c.pid, &status, block ? 0 : WNOHANG);
  if (r == c.pid) {
    c.reaped = true;
    c.status = status;
  } else if (r < 0 && errno == ECHILD) {
    c.reaped = true;
  }
}

std::optional<std::string> ProcessGroup::deathOf(std::size_t index) {
  ChildProcess& c = children_.at(index);
  reap(c, false);
  if (!c.reaped) return std::nullopt;
  return "(pid " + std::to_string(c.pid) + ") " + describeStatus(c.status) + "; its log: " +
         c.logFile;
}

void ProcessGroup::stopAll(std::chrono::milliseconds grace) {
  auto allReaped = [&] {
    for (auto& c : children_) reap(c, false);
    for (const auto& c : children_)
      if (!c.reaped) return false;
    return true;
  };
  auto waitFor = [&](std::chrono::milliseconds t) {
    const auto end = std::chrono::steady_clock::now() + t;
    while (!allReaped() && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return allReaped();
  };
  if (waitFor(grace)) return;
  for (auto& c : children_) {
    if (c.reaped) continue;
    c.signalled = true;
    ::kill(-c.pid, SIGTERM);
    ::kill(-c.pid, SIGCONT);  // a stopped (SIGSTOP) child must run to act on SIGTERM
  }
  if (waitFor(std::chrono::milliseconds(2000))) return;
  for (auto& c : children_) {
    if (c.reaped) continue;
    ::kill(-c.pid, SIGKILL);
  }
  for (auto& c : children_) reap(c, true);
}

std::optional<std::string> ProcessGroup::failedChild() const {
  for (const auto& c : children_) {
    if (!c.reaped || c.signalled || (WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0)) continue;
    return c.name + " (pid " + std::to_string(c.pid) + ") " + describeStatus(c.status) +
           " after the run; its log: " + c.logFile;
  }
  return std::nullopt;
}

std::vector<int> ProcessGroup::exitCodes() const {
  std::vector<int> out;
  for (const auto& c : children_) {
    if (WIFEXITED(c.status)) out.push_back(WEXITSTATUS(c.status));
    else if (WIFSIGNALED(c.status)) out.push_back(-WTERMSIG(c.status));
    else out.push_back(0);
  }
  return out;
}

}  // namespace armorflow::coupling
