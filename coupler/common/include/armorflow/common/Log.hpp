#pragma once
// A named logger per component (preCICE style). Output goes to stderr with the wall-clock time
// since start, level and name; warnings are counted per logger so a run can report them.
#include <atomic>
#include <map>
#include <sstream>
#include <string>
#include <string_view>

namespace armorflow {

// Builds a message with stream syntax: fmt() << "x = " << x.
class fmt {
 public:
  template <class T>
  fmt& operator<<(const T& v) {
    s_ << v;
    return *this;
  }
  operator std::string() const { return s_.str(); }  // NOLINT(google-explicit-constructor)
  std::string str() const { return s_.str(); }

 private:
  std::ostringstream s_;
};

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3 };

// The names of the levels as the command lines take them (--log-level, ARMORFLOW_LOG_LEVEL):
// debug, info, warning, error.
const std::map<std::string, LogLevel>& logLevelNames();

class Logger {
 public:
  explicit Logger(std::string name) : name_(std::move(name)) {}
  void debug(std::string_view msg) const { write(LogLevel::Debug, msg); }
  void info(std::string_view msg) const { write(LogLevel::Info, msg); }
  void warning(std::string_view msg) const;
  void error(std::string_view msg) const { write(LogLevel::Error, msg); }
  void debug(const fmt& m) const { debug(std::string_view(m.str())); }
  void info(const fmt& m) const { info(std::string_view(m.str())); }
  void warning(const fmt& m) const { warning(std::string_view(m.str())); }
  void error(const fmt& m) const { error(std::string_view(m.str())); }
  long warningCount() const { return warnings_.load(); }
  const std::string& name() const { return name_; }

  static void setLevel(LogLevel level);
  static LogLevel level();

 private:
  void write(LogLevel level, std::string_view msg) const;
  std::string name_;
  mutable std::atomic<long> warnings_{0};
};

}  // namespace armorflow
