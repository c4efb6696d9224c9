#pragma once
// Runs one coupled process group: launches or connects to the services, hand-shakes, agrees the
// time steps and runs the stages of every flow step (pre-flow, one-way, two-way, settle) with
// output, progress and fault handling. See docs/coupler.md.
#include <atomic>
#include <string>

#include "armorflow/common/Config.hpp"
#include "armorflow/coupling/RunSettings.hpp"

namespace armorflow::coupler {

struct RunOptions {
  std::string runDir;          // created if missing
  std::string executableDir;   // where dem_service / cfd_service are looked up first
  const std::atomic<bool>* stop = nullptr;
  // Continue the run in runDir from its latest complete checkpoint (docs/checkpoint.md).
  bool resume = false;
};

struct RunSummary {
  int exitCode = 0;
  std::string message;
  double wallSeconds = 0;
  double demSeconds = 0, cfdSeconds = 0, exchangeSeconds = 0;  // wall time split
  std::uint64_t couplingSteps = 0;
  double simulatedTime = 0;
};

RunSummary runCoupled(const coupling::RunSettings& settings, const config::Document& doc,
                      const RunOptions& options);

}  // namespace armorflow::coupler
