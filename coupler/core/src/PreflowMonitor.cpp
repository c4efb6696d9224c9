#include "armorflow/coupling/PreflowMonitor.hpp"

#include <algorithm>
#include <cmath>

#include "armorflow/common/Log.hpp"

namespace armorflow::coupling {

bool PreflowMonitor::update(double time, double residual, const std::vector<Vec3>& probeVelocity) {
  std::vector<double> speeds;
  for (const auto& v : probeVelocity) speeds.push_back(v.norm());
  history_.emplace_back(time, speeds);
  // Keep the newest sample at least `window` old, to compare against.
  while (history_.size() > 2 && history_[1].first <= time - s_.window) history_.pop_front();
  const double elapsed = time - start_;
  if (elapsed >= s_.maxTime - 1e-12) {
    reason_ = fmt() << "time limit " << s_.maxTime << " s reached (residual " << residual
                    << ", largest probe change " << lastChange_ << ")";
    return true;
  }
  if (elapsed < s_.minTime || elapsed < s_.window) return false;
  const auto& old = history_.front();
  if (time - old.first < s_.window - 1e-12) return false;
  double change = 0;
  for (std::size_t i = 0; i < speeds.size() && i < old.second.size(); ++i) {
    const double ref = std::max({std::fabs(speeds[i]), std::fabs(old.second[i]), 1e-3});
    change = std::max(change, std::fabs(speeds[i] - old.second[i]) / ref);
  }
  lastChange_ = change;
  if (residual <= s_.residualTolerance && change <= s_.probeChangeTolerance) {
    reason_ = fmt() << "developed after " << elapsed << " s: residual " << residual << " <= "
                    << s_.residualTolerance << ", largest probe change over " << s_.window
                    << " s " << change << " <= " << s_.probeChangeTolerance;
    return true;
  }
  return false;
}

}  // namespace armorflow::coupling
