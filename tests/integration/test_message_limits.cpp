// ZMQ_MAXMSGSIZE on both ends from the run's sizes (coupler/wire MessageLimit.hpp): the coupler
// hands its limit to the services it launches, and each end refuses, right after the hand-shake,
// a run whose frames would not fit the limit its socket was opened with. tiny.yaml: 128 cells and
// 4 particles, so the CFD may send frames of 256 * 128 = 32768 bytes, the DEM 32768 + 4 * 2048 =
// 40960 bytes. (An oversized frame itself: tests/wire/test_message_limit.cpp and test_faults.cpp.)
#include <gtest/gtest.h>

#include "Process.hpp"

using namespace armorflow::testing;
using namespace std::chrono_literals;

TEST(MessageLimits, LaunchedServicesGetTheCouplersLimitAndRefuseARunAboveIt) {
  const std::string dir = tempDir("limit-launched");
  const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                      dir + "/run", "--set", "coupling.max_message_bytes=35000"},
                     dir, 60s);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("dem_service reported an error: dem_service accepts frames of at most 35000 "
                       "bytes (--max-message-bytes) but this run (128 cells, 4 particles) may send "
                       "frames of up to 40960 bytes"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(gone({childPid(r.err, "dem_service"), childPid(r.err, "cfd_service")}));
}

TEST(MessageLimits, CouplerRefusesARunWhoseParticleCountExceedsItsLimit) {
  const std::string dir = tempDir("limit-coupler");
  const std::string ep = "ipc://" + dir + "/dem.sock";
  // A DEM started by hand with a large limit: it accepts the run, the coupler must not.
  Proc dem = spawn({bin("dem_service"), "--listen", ep, "--max-message-bytes", "1000000000",
                    "--idle-timeout", "20"},
                   dir + "/dem.out", dir + "/dem.err");
  ASSERT_TRUE(waitFor(dir + "/dem.err", "listening on", 10s)) << readFile(dir + "/dem.err");
  const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                      dir + "/run", "--set", "coupling.max_message_bytes=35000", "--set",
                      "services.dem.launch=false", "--set", "services.dem.endpoint=" + ep},
                     dir, 60s);
  killGroup(dem);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("the DEM reports 4 particles; with 128 cells frames of up to 40960 bytes "
                       "are expected, above the limit of 35000 bytes: set "
                       "coupling.max_message_bytes to at least 67108864"),
            std::string::npos)
      << r.err;
}
