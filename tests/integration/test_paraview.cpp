// The outputs that tools open: the tiny coupled run's results.xmf read by headless ParaView
// (pvpython, both its Xdmf3 and legacy XDMF readers) must give, for every snapshot and every
// temporal block (fluid grid, particles, balls), the point and cell counts, arrays and values of
// the HDF5 datasets (tests/integration/check_xdmf.py does the comparison).
#include <gtest/gtest.h>

#include <unistd.h>

#include "Process.hpp"

using namespace armorflow::testing;

namespace {
const char* kPvpython = "/usr/bin/pvpython";
}

TEST(ParaView, ResultsXmfMatchesTheHdf5DatasetsInEveryBlockAndStep) {
  if (::access(kPvpython, X_OK) != 0)
    GTEST_SKIP() << kPvpython << " is not installed (Debian package paraview): cannot check what "
                                 "ParaView reads";
  const std::string dir = tempDir("paraview");
  const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                      dir + "/run"},
                     dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto check = run({kPvpython, "--force-offscreen-rendering",
                          src("tests/integration/check_xdmf.py"), dir + "/run/results.xmf"},
                         dir, std::chrono::milliseconds(120000));
  const std::string out = check.out + check.err;
  EXPECT_EQ(check.code, 0) << out;
  EXPECT_EQ(out.find("MISMATCH"), std::string::npos) << out;
  // tiny.yaml: an 8 x 4 x 4 grid (225 points, 128 cells), four single-ball particles.
  const int snapshots = std::stoi(h5py(dir + "/run/results.h5", "len(f['snapshots'])"));
  EXPECT_GE(snapshots, 12);  // every 0.05 s of at least 0.62 s (as in test_stages.cpp)
  for (const char* reader : {"Xdmf3ReaderS", "XDMFReader"}) {
    const std::string n = std::to_string(snapshots);
    EXPECT_NE(out.find(std::string(reader) + " fluid: " + n + " steps, 225 points, 128 cells"),
              std::string::npos)
        << out;
    EXPECT_NE(out.find(std::string(reader) + " particles: " + n + " steps, 4 points, 4 cells"),
              std::string::npos)
        << out;
    EXPECT_NE(out.find(std::string(reader) + " balls: " + n + " steps, 4 points, 4 cells"),
              std::string::npos)
        << out;
  }
}
