#pragma once
// Model runs cached by their configuration (the diagnosis runs the same configs again and again:
// the baseline and the screening runs do not depend on the measured data). A run lives in
// DIR/<key>/ where key is a 64-bit FNV-1a hash of the build identity and the derived config's
// YAML text; it is reused when DIR/<key>/cache-key.txt holds the same text and the run finished
// with exit code 0. Safe to use from several threads and processes at once: a second request
// for a config that is running waits for it (a thread on the first, a process on the lock file
// DIR/<key>.lock).
#include <future>
#include <map>
#include <mutex>
#include <string>

#include "armorflow/analysis/ModelRunner.hpp"
#include "armorflow/common/Config.hpp"

namespace armorflow::analysis {

struct CachedRun {
  ModelRun run;
  bool reused = false;  // found in the cache (no run)
};

class RunCache {
 public:
  // `identity`: what else decides a run's result besides its config (the executables; see
  // buildIdentity); part of the key.
  RunCache(ModelRunner& runner, std::string dir, std::string identity);
  // Runs `doc` (or finds it). `label` describes the overrides for people (DIR/<key>/overrides.txt).
  CachedRun run(const config::Document& doc, const std::string& label);
  const std::string& dir() const { return dir_; }
  // Removes the runs of other builds (another identity) from the cache directory.
  void prune() const;
  int runsMade() const;
  int runsReused() const;

 private:
  CachedRun runNow(const config::Document& doc, const std::string& key, const std::string& text,
                   const std::string& label);
  ModelRunner& runner_;
  std::string dir_, identity_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_future<CachedRun>> pending_;
  int made_ = 0, reused_ = 0;
};

// "path size mtime" of the armorflow executable and of dem_service and cfd_service beside it.
std::string buildIdentity(const std::string& armorflowExecutable);

}  // namespace armorflow::analysis
