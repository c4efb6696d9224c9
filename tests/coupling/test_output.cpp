// Run output: the HDF5 file reads back what was written, with units, after every interval.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "armorflow/coupling/RunOutput.hpp"

using namespace armorflow;
using namespace armorflow::coupling;

namespace {
std::vector<double> readDoubles(const std::string& file, const std::string& path) {
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  hid_t sp = H5Dget_space(d);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));
  std::vector<double> v(n);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}
}  // namespace

TEST(RunOutput, SeriesProbesAndSnapshotsReadBackAfterEachInterval) {
  const auto dir = (std::filesystem::temp_directory_path() / ("armorflow-out-" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  GridSpec g;
  g.counts = {3, 2, 2};
  RunOutput out(dir, "t", g, "run: {name: t}\n");
  out.setProbes({"a", "b"}, {Vec3(0, 0, 0), Vec3(1, 1, 1)});
  for (int i = 1; i <= 5; ++i) {
    StepRecord r;
    r.time = 0.1 * i;
    r.step = static_cast<std::uint64_t>(i);
    r.stage = 3;
    out.addStep(r);
    out.addProbeSample(0.1 * i, {Vec3(i, 0, 0), Vec3(0, i, 0)}, {1.0 * i, 2.0 * i});
  }
  NamedArray cell{"porosity", "1", "cell", {12}, std::vector<double>(12, 0.5), {}};
  NamedArray pos{"position", "m", "particle", {2, 3}, {1, 2, 3, 4, 5, 6}, {}};
  NamedArray ids{"id", "1", "particle", {2}, {}, {7, 8}};
  out.writeSnapshot(0.5, 5, 3, {pos, ids}, {cell});
  const std::string h5 = out.h5Path();
  EXPECT_EQ(readDoubles(h5, "/series/time").size(), 5u);
  EXPECT_DOUBLE_EQ(readDoubles(h5, "/series/time")[4], 0.5);
  EXPECT_DOUBLE_EQ(readDoubles(h5, "/probes/velocity")[3 * 2 * 4 + 4], 5.0);  // step 5, probe b, y
  EXPECT_DOUBLE_EQ(readDoubles(h5, "/snapshots/000000/dem/position")[5], 6.0);
  EXPECT_EQ(readDoubles(h5, "/snapshots/000000/cfd/porosity").size(), 12u);
  // Appending more rows later extends the same datasets.
  StepRecord r;
  r.time = 0.6;
  out.addStep(r);
  out.flush();
  EXPECT_EQ(readDoubles(h5, "/series/time").size(), 6u);
  // The XDMF names the grid and the datasets.
  std::ifstream x(out.xdmfPath());
  std::stringstream ss;
  ss << x.rdbuf();
  EXPECT_NE(ss.str().find("Dimensions=\"3 3 4\""), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("results.h5:/snapshots/000000/cfd/porosity"), std::string::npos);
  EXPECT_NE(ss.str().find("NumberOfElements=\"2\""), std::string::npos);
  std::filesystem::remove_all(dir);
}
