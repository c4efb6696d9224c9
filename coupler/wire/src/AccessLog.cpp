#include "armorflow/wire/AccessLog.hpp"

namespace armorflow::wire {

namespace {
constexpr auto kWindow = std::chrono::seconds(10);
}

AccessLog::AccessLog(std::string serviceName, std::string endpoint)
    : log_(std::move(serviceName)), endpoint_(std::move(endpoint)) {}

void AccessLog::admitted(const std::string& address, const std::string& key,
                         const std::string& name) {
  AccessRecord r;
  r.admitted = true;
  r.address = address;
  r.key = key;
  r.name = name;
  write(r);
}

void AccessLog::refused(const std::string& address, const std::string& key,
                        const std::string& reason) {
  AccessRecord r;
  r.address = address;
  r.key = key;
  r.reason = reason;
  write(r);
}

void AccessLog::write(const AccessRecord& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++(r.admitted ? admitted_ : refused_);
  if (records_.size() == kMaxRecords) records_.erase(records_.begin());
  records_.push_back(r);

  const std::string id = (r.admitted ? "+" : "-") + r.reason + "|" + r.address + "|" + r.key;
  const auto now = std::chrono::steady_clock::now();
  if (throttle_.size() > 10000) throttle_.clear();  // many distinct peers: bound the memory
  auto [it, fresh] = throttle_.try_emplace(id);
  Throttle& t = it->second;
  if (!fresh && now - t.last < kWindow) {
    ++t.suppressed;
    return;
  }
  const std::string from = r.address.empty()
                               ? std::string(
                                     "an address that could not be read (the connection "
                                     "closed before the monitor saw it)")
                               : r.address;
  fmt line;
  if (r.admitted) {
    line << "admitted a connection on " << endpoint_ << " from " << from << ", CURVE key " << r.key
         << (r.name.empty() ? "" : " (" + r.name + ")");
  } else {
    line << "refused a connection on " << endpoint_ << " from " << from << ", CURVE key "
         << (r.key.empty() ? std::string("none or not known") : r.key) << ": " << r.reason;
  }
  if (t.suppressed > 0)
    line << " (" << t.suppressed << " more like it in the last "
         << std::chrono::duration<double>(now - t.last).count() << " s were not logged)";
  t.last = now;
  t.suppressed = 0;
  if (r.admitted)
    log_.info(line);
  else
    log_.warning(line);
}

long AccessLog::admittedCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return admitted_;
}
long AccessLog::refusedCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return refused_;
}
std::vector<AccessRecord> AccessLog::records() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return records_;
}

}  // namespace armorflow::wire
