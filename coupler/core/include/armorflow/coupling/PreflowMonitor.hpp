#pragma once
// Decides when the pre-flow (CFD alone) has developed: the continuity residual is below its
// tolerance AND every probe speed changed by less than a relative tolerance over a trailing
// window of simulated time; or the time limit is reached. Plain logic, unit-tested.
#include <deque>
#include <string>
#include <vector>

#include "armorflow/common/GridSpec.hpp"
#include "armorflow/coupling/RunSettings.hpp"

namespace armorflow::coupling {

class PreflowMonitor {
 public:
  PreflowMonitor(const PreflowSettings& s, double startTime) : s_(s), start_(startTime) {}
  // Everything the monitor has seen, for a checkpoint: a monitor rebuilt from it decides exactly
  // as the original would have.
  struct State {
    double start = 0;  // s
    std::vector<std::pair<double, std::vector<double>>> history;  // time (s), probe speeds (m/s)
    std::string reason;
    double lastChange = 0;
  };
  PreflowMonitor(const PreflowSettings& s, const State& st)
      : s_(s), start_(st.start), history_(st.history.begin(), st.history.end()),
        reason_(st.reason), lastChange_(st.lastChange) {}
  State state() const { return {start_, {history_.begin(), history_.end()}, reason_, lastChange_}; }
  // Records the state after a pre-flow step; returns true when the flow counts as developed.
  bool update(double time, double residual, const std::vector<Vec3>& probeVelocity);
  // Why it stopped (for the log): "developed: residual ... probe change ..." or "time limit".
  const std::string& reason() const { return reason_; }
  double largestProbeChange() const { return lastChange_; }

 private:
  PreflowSettings s_;
  double start_;
  std::deque<std::pair<double, std::vector<double>>> history_;  // time, probe speeds
  std::string reason_;
  double lastChange_ = 0;
};

}  // namespace armorflow::coupling
