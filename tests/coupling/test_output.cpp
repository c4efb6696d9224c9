// Run output: the HDF5 file reads back what was written, with units, after every interval.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <malloc.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "TempDir.hpp"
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

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A snapshot like the coupled runs write: particle arrays from the DEM, cell fields from the CFD.
void writeTypicalSnapshot(RunOutput& out, const GridSpec& g, std::size_t particles, int i) {
  const std::size_t cells = g.cellCount();
  std::vector<NamedArray> dem, cfd;
  for (const char* name : {"position", "velocity", "angular_velocity", "force", "torque"})
    dem.push_back(
        {name, "SI", "particle", {particles, 3}, std::vector<double>(3 * particles, i), {}});
  dem.push_back(
      {"orientation", "1", "particle", {particles, 4}, std::vector<double>(4 * particles, 1), {}});
  dem.push_back({"radius", "m", "particle", {particles}, std::vector<double>(particles, 0.02), {}});
  dem.push_back({"id", "1", "particle", {particles}, {}, std::vector<std::uint64_t>(particles, 7)});
  dem.push_back({"porosity", "1", "cell", {cells}, std::vector<double>(cells, 0.9), {}});
  for (const char* name : {"velocity", "pressure", "porosity", "k", "epsilon"})
    cfd.push_back({name, "SI", "cell", {cells}, std::vector<double>(cells, 0.5 * i), {}});
  StepRecord r;
  r.time = 0.01 * i;
  r.step = static_cast<std::uint64_t>(i);
  out.addStep(r);
  out.addProbeSample(0.01 * i, {Vec3(i, 0, 0)}, {1.0 * i});
  out.writeSnapshot(0.01 * i, static_cast<std::uint64_t>(i), 3, dem, cfd);
}

std::string tempRunDir(const std::string& tag) {
  return armorflow::testing::freshTempDir("out-" + tag);
}
}  // namespace

TEST(RunOutput, SeriesProbesAndSnapshotsReadBackAfterEachInterval) {
  const auto dir = tempRunDir("series");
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

// The modelled k at the probes: /probes/k appears with the first sample that carries it, rows
// before it (and samples without it) are NaN, so k stays row-aligned with /probes/time.
TEST(RunOutput, ProbeKRowsAlignedWithTimeAndNaNWhereAbsent) {
  const auto dir = tempRunDir("probek");
  GridSpec g;
  g.counts = {3, 2, 2};
  RunOutput out(dir, "t", g, "run: {name: t}\n");
  out.setProbes({"a", "b"}, {Vec3(0, 0, 0), Vec3(1, 1, 1)});
  out.addProbeSample(0.1, {Vec3(1, 0, 0), Vec3(0, 1, 0)}, {1.0, 2.0});  // laminar start
  out.flush();
  out.addProbeSample(0.2, {Vec3(1, 0, 0), Vec3(0, 1, 0)}, {1.0, 2.0}, {0.01, 0.02});
  out.addProbeSample(0.3, {Vec3(1, 0, 0), Vec3(0, 1, 0)}, {1.0, 2.0});  // none: NaN
  out.addProbeSample(0.4, {Vec3(1, 0, 0), Vec3(0, 1, 0)}, {1.0, 2.0}, {0.03, 0.04});
  out.flush();
  const auto k = readDoubles(out.h5Path(), "/probes/k");
  ASSERT_EQ(k.size(), 8u);  // 4 rows x 2 probes
  EXPECT_TRUE(std::isnan(k[0]) && std::isnan(k[1]));
  EXPECT_EQ(k[2], 0.01);
  EXPECT_EQ(k[3], 0.02);
  EXPECT_TRUE(std::isnan(k[4]) && std::isnan(k[5]));
  EXPECT_EQ(k[7], 0.04);
  EXPECT_EQ(readDoubles(out.h5Path(), "/probes/time").size(), 4u);
  std::filesystem::remove_all(dir);
}

// Snapshots share the array layout they repeat; one that differs (here the particle count) gets
// its own, and results.xmf still lists every snapshot with its own layout, in order.
TEST(RunOutput, SnapshotsShareRepeatedLayoutsAndTheXdmfListsEachInOrder) {
  const auto dir = tempRunDir("layouts");
  GridSpec g;
  g.counts = {3, 2, 2};
  RunOutput out(dir, "t", g, "run: {name: t}\n");
  out.setProbes({"a"}, {Vec3(0, 0, 0)});
  const std::size_t counts[] = {2, 2, 3, 2, 2};
  for (int i = 0; i < 5; ++i) writeTypicalSnapshot(out, g, counts[i], i + 1);
  EXPECT_EQ(out.snapshotCount(), 5u);
  EXPECT_EQ(out.layoutCount(), 2u);
  const std::string x = readText(out.xdmfPath());
  // Each particle block: "<snapshot>:<NumberOfElements>@<Time>", in the order of the file.
  std::vector<std::string> seen;
  const std::string open = "<Grid Name=\"particles\" GridType=\"Uniform\">";
  auto between = [&](std::size_t from, const std::string& a, const std::string& b) {
    const std::size_t p = x.find(a, from) + a.size();
    return x.substr(p, x.find(b, p) - p);
  };
  for (std::size_t p = x.find(open); p != std::string::npos; p = x.find(open, p + 1))
    seen.push_back(between(p, "results.h5:/snapshots/", "/dem/position") + ":" +
                   between(p, "NumberOfElements=\"", "\"") + "@" +
                   between(p, "<Time Value=\"", "\""));
  const std::vector<std::string> expected = {
      "000000:2@0.01", "000001:2@0.02", "000002:3@0.029999999999999999",
      "000003:2@0.040000000000000001", "000004:2@0.050000000000000003"};
  EXPECT_EQ(seen, expected) << x;
  // Every snapshot's fluid block, each with the two porosities told apart.
  std::size_t fluidBlocks = 0;
  for (std::size_t p = 0;
       (p = x.find("<Grid Name=\"fluid\" GridType=\"Uniform\">", p)) != std::string::npos; ++p)
    ++fluidBlocks;
  EXPECT_EQ(fluidBlocks, 5u);
  EXPECT_NE(x.find("results.h5:/snapshots/000004/cfd/porosity"), std::string::npos);
  EXPECT_NE(x.find("Name=\"dem_porosity\""), std::string::npos);
  std::filesystem::remove_all(dir);
}

// The coupler's memory per output interval (the one-hour soak, bench/soak/README.md): with the
// executables' allocation policy (freed memory is kept, never returned: common/Memory.hpp) the
// heap is the high-water mark of everything ever allocated. Writing 100 more snapshots after a
// warm-up of 20 must raise it by less than 32 KiB (about 330 B per snapshot; the index itself
// holds 16 B each). Before the fix, results.xmf was built in memory at every output and each
// snapshot kept its own array list: the heap grew by 1124 KiB over these 100 snapshots (2.6 times
// the 437 KiB of results.xmf); with the fix by 0 KiB.
TEST(RunOutput, HeapStaysBoundedOverManySnapshots) {
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 0);
  const auto dir = tempRunDir("heap");
  GridSpec g;
  g.counts = {8, 4, 4};
  RunOutput out(dir, "t", g, "run: {name: t}\n");
  out.setProbes({"a"}, {Vec3(0, 0, 0)});
  int i = 0;
  while (i < 20) writeTypicalSnapshot(out, g, 20, ++i);
  const std::size_t before = mallinfo2().arena;
  while (i < 120) writeTypicalSnapshot(out, g, 20, ++i);
  const std::size_t after = mallinfo2().arena;
  const std::size_t xdmfBytes = std::filesystem::file_size(out.xdmfPath());
  std::cout << "heap " << before / 1024 << " KiB after 20 snapshots, " << after / 1024
            << " KiB after 120 (+" << static_cast<double>(after - before) / 1024
            << " KiB); results.xmf " << xdmfBytes / 1024 << " KiB\n";
  EXPECT_EQ(out.snapshotCount(), 120u);
  EXPECT_EQ(out.layoutCount(), 1u);
  EXPECT_GT(xdmfBytes, 120u * 3072);  // the index on disk does grow (about 3 KiB per snapshot)
  EXPECT_LT(after - before, 32u * 1024);
  std::filesystem::remove_all(dir);
}
