// Checkpoints on disk and the output of a resumed run: the manifest names only complete
// checkpoints, the newest K are kept, a damaged part is detected by its size or CRC-32 and the
// previous checkpoint is used; a resumed RunOutput keeps exactly what the checkpoint recorded.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "TempDir.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/CheckpointStore.hpp"
#include "armorflow/coupling/DurableFile.hpp"
#include "armorflow/coupling/RunOutput.hpp"

using namespace armorflow;
using namespace armorflow::coupling;
namespace fs = std::filesystem;

namespace {
std::string freshDir(const std::string& tag) {
  return armorflow::testing::freshTempDir("ckpt-" + tag);
}
std::vector<std::pair<std::string, std::string>> partsFor(int i) {
  return {
      {"coupler", "coupler state " + std::to_string(i)},
      {"dem_service", std::string(1000 + static_cast<std::size_t>(i), static_cast<char>('a' + i))}};
}
std::size_t rows(const std::string& file, const std::string& path) {
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  hid_t sp = H5Dget_space(d);
  hsize_t dims[4] = {0, 0, 0, 0};
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return static_cast<std::size_t>(dims[0]);
}
bool linkExists(const std::string& file, const std::string& path) {
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const bool e = H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0;
  H5Fclose(f);
  return e;
}
}  // namespace

TEST(CheckpointStore, ManifestNamesTheNewestKAndTheyLoadBack) {
  const std::string dir = freshDir("keep");
  CheckpointStore store(dir, 2);
  for (int i = 1; i <= 3; ++i)
    store.write(static_cast<std::uint64_t>(10 * i), 0.1 * i, "two-way", partsFor(i));
  ASSERT_EQ(store.entries().size(), 2u);
  EXPECT_EQ(store.entries()[0].id, "step-000000020");
  EXPECT_EQ(store.entries()[1].id, "step-000000030");
  EXPECT_FALSE(fs::exists(fs::path(dir) / "step-000000010")) << "the oldest beyond keep is removed";
  // The manifest on disk says the same, with sizes and checksums.
  const auto onDisk = CheckpointStore::readManifest(dir);
  ASSERT_EQ(onDisk.size(), 2u);
  EXPECT_EQ(onDisk[1].step, 30u);
  EXPECT_DOUBLE_EQ(onDisk[1].time, 0.3);
  EXPECT_EQ(onDisk[1].parts[1].bytes, 1003u);
  EXPECT_EQ(onDisk[1].parts[1].crc32, crc32Of(partsFor(3)[1].second));
  const auto ck = CheckpointStore::loadLatest(dir);
  EXPECT_EQ(ck.entry.id, "step-000000030");
  EXPECT_EQ(ck.parts.at("coupler"), "coupler state 3");
  EXPECT_EQ(ck.parts.at("dem_service"), partsFor(3)[1].second);
  EXPECT_TRUE(ck.skipped.empty());
  // A second store on the same directory (a resumed run) continues the list.
  CheckpointStore again(dir, 2);
  EXPECT_EQ(again.entries().size(), 2u);
  fs::remove_all(dir);
}

TEST(CheckpointStore, DamagedNewestCheckpointFallsBackToThePreviousOne) {
  const std::string dir = freshDir("damaged");
  CheckpointStore store(dir, 3);
  for (int i = 1; i <= 3; ++i)
    store.write(static_cast<std::uint64_t>(i), 0.1 * i, "settle", partsFor(i));
  const fs::path newest = fs::path(dir) / "step-000000003" / "dem_service.state";
  {  // same size, one byte changed: only the CRC-32 tells
    std::fstream f(newest, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(500);
    f.put('#');
  }
  auto ck = CheckpointStore::loadLatest(dir);
  EXPECT_EQ(ck.entry.id, "step-000000002");
  ASSERT_EQ(ck.skipped.size(), 1u);
  EXPECT_NE(ck.skipped[0].find("dem_service.state has CRC-32"), std::string::npos) << ck.skipped[0];
  fs::resize_file(fs::path(dir) / "step-000000002" / "coupler.state", 3);  // truncated
  ck = CheckpointStore::loadLatest(dir);
  EXPECT_EQ(ck.entry.id, "step-000000001");
  ASSERT_EQ(ck.skipped.size(), 2u);
  EXPECT_NE(ck.skipped[1].find("coupler.state has 3 bytes, the manifest records 15"),
            std::string::npos)
      << ck.skipped[1];
  fs::remove(fs::path(dir) / "step-000000001" / "coupler.state");
  try {
    CheckpointStore::loadLatest(dir);
    FAIL() << "no intact checkpoint left";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Io);
    EXPECT_NE(std::string(e.what()).find("no intact checkpoint in " + dir), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("coupler.state is missing"), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(CheckpointStore, InterruptedWritesAreNeverNamedAndAreCleanedUp) {
  const std::string dir = freshDir("interrupted");
  try {
    CheckpointStore::loadLatest(dir);
    FAIL() << "an empty directory has no checkpoint";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("manifest.yaml does not exist"), std::string::npos)
        << e.what();
  }
  CheckpointStore store(dir, 3);
  store.write(5, 0.5, "two-way", partsFor(1));
  store.write(9, 0.9, "two-way", partsFor(2));
  // What a kill leaves: a half-written checkpoint directory and a manifest being replaced.
  fs::create_directories(fs::path(dir) / "step-000000012.part");
  std::ofstream(fs::path(dir) / "step-000000012.part" / "coupler.state") << "half";
  std::ofstream(fs::path(dir) / "manifest.yaml.part") << "format: armorflow-chec";
  EXPECT_EQ(CheckpointStore::loadLatest(dir).entry.id, "step-000000009");
  // A resumed run from step 5 forgets step 9 and removes everything the manifest does not name.
  CheckpointStore resumed(dir, 3);
  resumed.dropAfter(5);
  EXPECT_EQ(CheckpointStore::readManifest(dir).size(), 1u);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "step-000000009"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "step-000000012.part"));
  EXPECT_EQ(CheckpointStore::loadLatest(dir).entry.id, "step-000000005");
  fs::remove_all(dir);
}

TEST(RunOutput, ResumedOutputKeepsWhatTheCheckpointRecordedAndContinues) {
  const std::string dir = freshDir("resume-out");
  GridSpec g;
  g.counts = {3, 2, 2};
  NamedArray cell{"porosity", "1", "cell", {12}, std::vector<double>(12, 0.5), {}};
  NamedArray pos{"position", "m", "particle", {2, 3}, {1, 2, 3, 4, 5, 6}, {}};
  auto steps = [](RunOutput& out, int from, int to) {
    for (int i = from; i <= to; ++i) {
      StepRecord r;
      r.time = 0.1 * i;
      r.step = static_cast<std::uint64_t>(i);
      out.addStep(r);
      out.addProbeSample(0.1 * i, {Vec3(i, 0, 0)}, {1.0 * i}, {0.01 * i});
    }
  };
  OutputPosition at;
  {
    RunOutput out(dir, "t", g, "run: {name: t}\n");
    out.setProbes({"a"}, {Vec3(0, 0, 0)});
    steps(out, 1, 4);
    out.writeSnapshot(0.4, 4, 3, {pos}, {cell});
    steps(out, 5, 6);
    out.flush();  // a checkpoint after step 6
    at = out.position();
    EXPECT_EQ(at.seriesRows, 6u);
    EXPECT_EQ(at.probeRows, 6u);
    EXPECT_EQ(at.snapshots, 1u);
    steps(out, 7, 8);  // written after the checkpoint: goes on resume
    out.writeSnapshot(0.8, 8, 3, {pos}, {cell});
  }
  const std::string h5 = dir + "/results.h5";
  EXPECT_EQ(rows(h5, "/series/time"), 8u);
  EXPECT_TRUE(fs::exists(dir + "/snapshots/000001.h5"));
  // Leftovers of a kill during a write.
  std::ofstream(dir + "/results.h5.part") << "partial";
  std::ofstream(dir + "/snapshots/000002.h5.part") << "partial";
  {
    RunOutput out(dir, g, at);
    EXPECT_EQ(out.position().seriesRows, 6u);
    EXPECT_EQ(out.snapshotCount(), 1u);
    EXPECT_EQ(rows(h5, "/series/time"), 6u);
    EXPECT_EQ(rows(h5, "/probes/velocity"), 6u);
    EXPECT_EQ(rows(h5, "/probes/k"), 6u) << "k is truncated with the other probe rows";
    EXPECT_EQ(rows(h5, "/probes/position"), 1u) << "probe positions are not rows in time";
    EXPECT_FALSE(linkExists(h5, "/snapshots/000001"));
    EXPECT_FALSE(fs::exists(dir + "/snapshots/000001.h5"));
    EXPECT_FALSE(fs::exists(dir + "/results.h5.part"));
    EXPECT_FALSE(fs::exists(dir + "/snapshots/000002.h5.part"));
    // The resumed run continues the same series and numbering.
    steps(out, 7, 9);
    out.writeSnapshot(0.9, 9, 4, {pos}, {cell});
    EXPECT_EQ(rows(h5, "/series/time"), 9u);
    EXPECT_EQ(rows(h5, "/snapshots/000001/dem/position"), 2u);
    EXPECT_EQ(rows(h5, "/probes/k"), 9u) << "the resumed run appends k without padding";
  }
  // The XDMF index names the kept and the new snapshot, the removed one only once.
  std::ifstream x(dir + "/results.xmf");
  std::stringstream ss;
  ss << x.rdbuf();
  EXPECT_NE(ss.str().find("results.h5:/snapshots/000000/cfd/porosity"), std::string::npos)
      << ss.str();
  EXPECT_NE(ss.str().find("<Time Value=\"0.9"), std::string::npos) << ss.str();
  EXPECT_EQ(ss.str().find("<Time Value=\"0.8"), std::string::npos) << ss.str();
  // A checkpoint that records more than the file holds is refused, naming both counts.
  OutputPosition tooMuch = at;
  tooMuch.seriesRows = 50;
  try {
    RunOutput out(dir, g, tooMuch);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Io);
    EXPECT_NE(std::string(e.what()).find("has 9 rows, the checkpoint records 50"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}
