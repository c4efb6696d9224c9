// ProcessGroup::failedChild: after stopAll, a child that ended badly by itself is named (a
// nonzero exit code, or a signal stopAll did not send); one that exited with 0, or that stopAll
// had to stop, is not. The coupler fails a finished run on it (a service's crash or sanitizer
// report when it exits, scripts/sanitize.sh). Label integration: it starts processes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "TempDir.hpp"
#include "armorflow/coupling/ProcessGroup.hpp"

using namespace armorflow::coupling;
using namespace std::chrono_literals;

namespace {
std::string logIn(const std::string& name) {
  static const std::filesystem::path dir = armorflow::testing::freshTempDir("pg");
  return (dir / (name + ".log")).string();
}
}  // namespace

TEST(ProcessGroup, ChildExitingWithAnErrorByItselfIsNamedWithItsCodeAndLog) {
  ProcessGroup g;
  g.launch("ok", {"/bin/sh", "-c", "exit 0"}, logIn("ok"));
  const auto i = g.launch("bad", {"/bin/sh", "-c", "sleep 0.2; exit 3"}, logIn("bad"));
  g.stopAll(5000ms);
  const auto failed = g.failedChild();
  ASSERT_TRUE(failed.has_value());
  EXPECT_EQ(*failed, "bad (pid " + std::to_string(g.child(i).pid) +
                         ") exited with code 3 after the run; its log: " + logIn("bad"));
}

TEST(ProcessGroup, ChildKilledByASignalItDidNotGetFromStopAllIsNamed) {
  ProcessGroup g;
  g.launch("crash", {"/bin/sh", "-c", "kill -SEGV $$"}, logIn("crash"));
  g.stopAll(5000ms);
  const auto failed = g.failedChild();
  ASSERT_TRUE(failed.has_value());
  EXPECT_NE(failed->find("crash (pid "), std::string::npos) << *failed;
  EXPECT_NE(failed->find(") was killed by signal 11"), std::string::npos) << *failed;
}

TEST(ProcessGroup, ChildrenExitingWithZeroOrStoppedByStopAllAreNotFailures) {
  ProcessGroup g;
  g.launch("ok", {"/bin/sh", "-c", "exit 0"}, logIn("ok2"));
  // Exits 3 on SIGTERM: stopped by stopAll after the grace, its exit code does not count.
  g.launch("slow", {"/bin/sh", "-c", "trap 'exit 3' TERM; while :; do sleep 0.05; done"},
           logIn("slow"));
  g.stopAll(300ms);
  EXPECT_EQ(g.exitCodes(), (std::vector<int>{0, 3}));
  EXPECT_FALSE(g.failedChild().has_value()) << *g.failedChild();
}
