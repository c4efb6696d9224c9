#pragma once
// What a CURVE service admitted and refused: every decision is counted and kept (the last
// kMaxRecords), and logged, at most once per 10 s for the same (decision, reason, host, key) so
// that a client retrying every 100 ms cannot flood the log; the next line says how many similar
// ones were not logged. Thread-safe: the ZAP handler and the connection monitor write from their
// own threads.
#include <chrono>
#include <cstddef>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "armorflow/common/Log.hpp"

namespace armorflow::wire {

struct AccessRecord {
  bool admitted = false;
  std::string address;  // the peer's IP address; "" = not known
  std::string key;      // its CURVE public key (Z85); "" = none or not known
  std::string name;     // admitted: the name of the key in the authorised-keys file
  std::string reason;   // refused: why
};

class AccessLog {
 public:
  static constexpr std::size_t kMaxRecords = 1000;
  // `endpoint`: the service's bound endpoint, named in every line.
  AccessLog(std::string serviceName, std::string endpoint);
  void admitted(const std::string& address, const std::string& key, const std::string& name);
  void refused(const std::string& address, const std::string& key, const std::string& reason);
  long admittedCount() const;
  long refusedCount() const;
  std::vector<AccessRecord> records() const;

 private:
  void write(const AccessRecord& r);
  Logger log_;
  std::string endpoint_;
  mutable std::mutex mutex_;
  std::vector<AccessRecord> records_;
  long admitted_ = 0, refused_ = 0;
  struct Throttle {
    std::chrono::steady_clock::time_point last;
    long suppressed = 0;
  };
  std::map<std::string, Throttle> throttle_;
};

}  // namespace armorflow::wire
