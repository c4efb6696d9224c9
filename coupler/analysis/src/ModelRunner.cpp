#include "armorflow/analysis/ModelRunner.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "armorflow/common/Error.hpp"

namespace armorflow::analysis {
namespace fs = std::filesystem;

namespace {

std::string statusMessage(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "status.txt");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("message: ", 0) == 0) return line.substr(9);
  return "";
}

std::string lastLine(const std::string& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace

ModelRun ProcessRunner::run(const config::Document& doc, const std::string& dir) {
  ModelRun r;
  r.dir = dir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw ioError("cannot create the run directory " + dir + ": " + ec.message());
  const std::string input = (fs::path(dir) / "input.yaml").string();
  {
    std::ofstream out(input);
    out << "# configuration of this evaluation (derived from " << doc.file() << ")\n" << doc.dump() << "\n";
    if (!out) throw ioError("cannot write " + input);
  }
  const std::string log = (fs::path(dir) / "run.log").string();
  std::vector<std::string> argv{exe_, "run", input, "--out", dir};
  const auto t0 = std::chrono::steady_clock::now();
  // Everything the child needs is built before fork: callers may run evaluations from several
  // threads (the diagnosis), and only async-signal-safe calls are allowed between fork and exec.
  std::vector<char*> childArgv;
  for (auto& s : argv) childArgv.push_back(s.data());
  childArgv.push_back(nullptr);
  const std::string execFailed = "cannot execute " + exe_ + "\n";
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw Error(ExitCode::Internal, std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    ::execv(childArgv[0], childArgv.data());
    (void)!::write(2, execFailed.data(), execFailed.size());
    ::_exit(127);
  }
  bool signalled = false;
  int status = 0;
  while (true) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) throw Error(ExitCode::Internal, std::string("waitpid failed: ") + std::strerror(errno));
    if (stop_ && *stop_ && !signalled) {
      ::kill(pid, SIGTERM);
      signalled = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  r.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (WIFEXITED(status)) {
    r.exitCode = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.exitCode = 128 + WTERMSIG(status);
  }
  r.message = statusMessage(dir);
  if (r.message.empty()) r.message = lastLine(log);
  if (r.exitCode == 127 && r.message.empty()) r.message = "cannot execute " + exe_;
  return r;
}

}  // namespace armorflow::analysis
