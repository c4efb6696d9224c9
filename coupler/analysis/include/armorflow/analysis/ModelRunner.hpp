#pragma once
// One evaluation of the coupled model: a config in, a run directory with results.h5 out. The
// calibration, the synthetic data and (later) the diagnosis all run the model through this
// interface, so tests can substitute a fake and the way of running can change in one place.
#include <atomic>
#include <string>

#include "armorflow/common/Config.hpp"

namespace armorflow::analysis {

struct ModelRun {
  int exitCode = 0;      // the coupler's exit code (README "Exit codes"); 0 = success
  std::string message;   // status.txt message, or why the run could not start
  double wallSeconds = 0;
  std::string dir;       // the run directory
};

class ModelRunner {
 public:
  virtual ~ModelRunner() = default;
  // Runs `doc` into `dir` (created; must not hold an earlier run).
  virtual ModelRun run(const config::Document& doc, const std::string& dir) = 0;
};

// Runs `ARMORFLOW run DIR/input.yaml --out DIR` as a child process (stdout and stderr into
// DIR/run.log). A separate process per evaluation: a crash, a numerical failure or a hung peer
// of one evaluation ends that evaluation only, and the coupler's own supervision (time-outs,
// child clean-up) applies unchanged. The child gets SIGTERM if this process dies or `stop` is
// set.
class ProcessRunner : public ModelRunner {
 public:
  explicit ProcessRunner(std::string armorflowExecutable, const std::atomic<bool>* stop = nullptr)
      : exe_(std::move(armorflowExecutable)), stop_(stop) {}
  ModelRun run(const config::Document& doc, const std::string& dir) override;

 private:
  std::string exe_;
  const std::atomic<bool>* stop_;
};

}  // namespace armorflow::analysis
