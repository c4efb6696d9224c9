#include "armorflow/common/Log.hpp"

#include <chrono>
#include <cstdio>
#include <mutex>

namespace armorflow {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::Info)};
std::mutex g_mutex;
const auto g_start = std::chrono::steady_clock::now();
const char* levelName(LogLevel l) {
  switch (l) {
    case LogLevel::Debug:
      return "debug";
    case LogLevel::Info:
      return "info";
    case LogLevel::Warning:
      return "WARNING";
    case LogLevel::Error:
      return "ERROR";
  }
  return "?";
}
}  // namespace

const std::map<std::string, LogLevel>& logLevelNames() {
  static const std::map<std::string, LogLevel> names{{"debug", LogLevel::Debug},
                                                     {"info", LogLevel::Info},
                                                     {"warning", LogLevel::Warning},
                                                     {"error", LogLevel::Error}};
  return names;
}

void Logger::setLevel(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel Logger::level() { return static_cast<LogLevel>(g_level.load()); }

void Logger::warning(std::string_view msg) const {
  ++warnings_;
  write(LogLevel::Warning, msg);
}

void Logger::write(LogLevel level, std::string_view msg) const {
  if (static_cast<int>(level) < g_level.load()) return;
  const double t =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - g_start).count();
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "[%9.3f] %-7s %s: %.*s\n", t, levelName(level), name_.c_str(),
               static_cast<int>(msg.size()), msg.data());
  std::fflush(stderr);
}

}  // namespace armorflow
