#pragma once
// Test helpers: run the real executables as processes, wait with timeouts, read their output.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "TempDir.hpp"

namespace armorflow::testing {

inline std::string bin(const std::string& name) {
  return std::string(ARMORFLOW_BINARY_DIR) + "/bin/" + name;
}
inline std::string src(const std::string& rel) {
  return std::string(ARMORFLOW_SOURCE_DIR) + "/" + rel;
}

inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::string tempDir(const std::string& tag) { return freshTempDir("it-" + tag); }

struct Proc {
  pid_t pid = -1;
  std::string out, err;  // files
  int status = -1;
  bool done = false;
};

inline Proc spawn(const std::vector<std::string>& argv, const std::string& outFile,
                  const std::string& errFile) {
  Proc p;
  p.out = outFile;
  p.err = errFile;
  p.pid = ::fork();
  if (p.pid == 0) {
    ::setpgid(0, 0);
    FILE* o = std::freopen(outFile.c_str(), "w", stdout);
    FILE* e = std::freopen(errFile.c_str(), "w", stderr);
    (void)o;
    (void)e;
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execv(a[0], a.data());
    ::_exit(127);
  }
  return p;
}

// Waits for exit; returns the exit code (128 + signal when killed), or nothing on timeout.
inline std::optional<int> waitExit(Proc& p, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!p.done) {
    int st = 0;
    const pid_t r = ::waitpid(p.pid, &st, WNOHANG);
    if (r == p.pid) {
      p.done = true;
      p.status = st;
      break;
    }
    if (std::chrono::steady_clock::now() > end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (WIFEXITED(p.status)) return WEXITSTATUS(p.status);
  if (WIFSIGNALED(p.status)) return 128 + WTERMSIG(p.status);
  return -1;
}

inline void killGroup(Proc& p) {
  if (p.done || p.pid <= 0) return;
  ::kill(-p.pid, SIGKILL);
  ::kill(p.pid, SIGKILL);
  waitExit(p, std::chrono::milliseconds(5000));
}

// Runs to completion and returns {exit code, stdout, stderr}.
struct Result {
  int code = -1;
  std::string out, err;
  double seconds = 0;
};
inline Result run(const std::vector<std::string>& argv, const std::string& dir,
                  std::chrono::milliseconds timeout = std::chrono::milliseconds(300000)) {
  const auto t0 = std::chrono::steady_clock::now();
  Proc p = spawn(argv, dir + "/stdout.txt", dir + "/stderr.txt");
  auto code = waitExit(p, timeout);
  if (!code) {
    killGroup(p);
    code = -2;
  }
  return {*code, readFile(p.out), readFile(p.err),
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

// Waits until `file` contains `pattern`.
inline bool waitFor(const std::string& file, const std::string& pattern,
                    std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (readFile(file).find(pattern) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// The pid the coupler logged for a child: "launched dem_service (pid 123)".
inline pid_t childPid(const std::string& stderrText, const std::string& name) {
  std::smatch m;
  const std::regex re("launched " + name + " \\(pid ([0-9]+)\\)");
  if (std::regex_search(stderrText, m, re)) return static_cast<pid_t>(std::stol(m[1]));
  return -1;
}
inline bool alive(pid_t pid) { return pid > 0 && (::kill(pid, 0) == 0); }

// True when no process has the given pids left (zombies count as gone: their parent reaps them).
inline bool gone(const std::vector<pid_t>& pids) {
  for (pid_t p : pids) {
    if (!alive(p)) continue;
    std::ifstream st("/proc/" + std::to_string(p) + "/stat");
    std::string s;
    std::getline(st, s);
    const auto close = s.rfind(')');
    if (close != std::string::npos && close + 2 < s.size() && s[close + 2] == 'Z') continue;
    return false;
  }
  return true;
}

// Reads an HDF5 file with h5py and prints `expr` (Python, with `f` the open file).
inline std::string h5py(const std::string& file, const std::string& expr) {
  const std::string cmd = "/usr/bin/python3 -c \"import h5py, numpy as np; f = h5py.File('" + file +
                          "', 'r'); print(" + expr + ")\" 2>&1";
  std::string out;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return "popen failed";
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  ::pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

}  // namespace armorflow::testing
