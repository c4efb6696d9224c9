#pragma once
// A fresh directory for a test's files: unique per call (mkdtemp, so no two test processes and
// no earlier run share one, whatever their pids), removed when the test process ends with every
// test passed; kept and named on stderr when a test failed, so its files can be read.
// ARMORFLOW_KEEP_TEST_FILES=1 keeps them always.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace armorflow::testing {

namespace detail {
class TempDirRegistry {
 public:
  static TempDirRegistry& instance() {
    static TempDirRegistry r;
    return r;
  }
  void add(const std::string& dir) {
    std::lock_guard<std::mutex> lock(mutex_);
    dirs_.push_back(dir);
  }
  ~TempDirRegistry() {
    if (::getpid() != owner_) return;  // a forked child leaves its parent's directories alone
    const char* keep = std::getenv("ARMORFLOW_KEEP_TEST_FILES");
    const bool passed = ::testing::UnitTest::GetInstance()->Passed();
    for (const auto& d : dirs_) {
      if (passed && !(keep && std::string(keep) == "1")) {
        std::error_code ec;
        std::filesystem::remove_all(d, ec);
      } else {
        std::cerr << "test files kept in " << d << "\n";
      }
    }
  }

 private:
  TempDirRegistry() : owner_(::getpid()) {}
  pid_t owner_;
  std::mutex mutex_;
  std::vector<std::string> dirs_;
};
}  // namespace detail

// A new empty directory /tmp/armorflow-<tag>-XXXXXX.
inline std::string freshTempDir(const std::string& tag) {
  std::string pattern =
      (std::filesystem::temp_directory_path() / ("armorflow-" + tag + "-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr)
    throw std::runtime_error("cannot create a test directory from " + pattern);
  detail::TempDirRegistry::instance().add(pattern);
  return pattern;
}

}  // namespace armorflow::testing
