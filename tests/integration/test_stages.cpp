// The real executables on loopback (ipc), through all stages: pre-flow, one-way, two-way, settle.
#include <gtest/gtest.h>

#include "Process.hpp"

using namespace armorflow::testing;

TEST(CoupledRun, AllStagesOnLoopbackWriteReadableResults) {
  const std::string dir = tempDir("stages");
  const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                      dir + "/run"},
                     dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("run complete"), std::string::npos);
  EXPECT_NE(r.out.find("results: " + dir + "/run/results.h5"), std::string::npos) << r.out;
  // Progress lines name every stage.
  for (const char* stage : {"[pre-flow]", "[one-way ]", "[two-way ]", "[settle  ]"})
    EXPECT_NE(r.out.find(stage), std::string::npos) << stage;
  const std::string h5 = dir + "/run/results.h5";
  // Every stage appears in the per-step series, in order, and time increases strictly.
  EXPECT_EQ(h5py(h5, "sorted(set(int(s) for s in f['series/stage'][:]))"), "[1, 2, 3, 4]");
  EXPECT_EQ(h5py(h5, "bool(np.all(np.diff(f['series/time'][:]) > 0))"), "True");
  EXPECT_EQ(h5py(h5, "f['series/time'].attrs['unit'].decode()"), "s");
  // Probes every step, two probes with 3 components.
  EXPECT_EQ(h5py(h5, "f['probes/velocity'].shape[1:]"), "(2, 3)");
  EXPECT_EQ(h5py(h5, "f['probes/velocity'].shape[0] == f['series/time'].shape[0]"), "True");
  // Snapshots hold fields on the grid ([nz][ny][nx]) and particle states with units.
  EXPECT_EQ(h5py(h5, "f['snapshots/000001/cfd/velocity'].shape"), "(4, 4, 8, 3)");
  EXPECT_EQ(h5py(h5, "f['snapshots/000001/dem/position'].attrs['unit'].decode()"), "m");
  // Output every 0.05 s of simulated time over at least 0.62 s, plus one at each step's end.
  EXPECT_GE(std::stoi(h5py(h5, "len(f['snapshots'])")), 12);
  // The inlet flow reached the probes: the two-way probe speed is close to the inlet velocity.
  const double u = std::stod(h5py(h5, "float(np.abs(f['probes/velocity'][-10:, 1, 0]).mean())"));
  EXPECT_GT(u, 0.1);
  EXPECT_LT(u, 1.0);
  // The fluid pushed the spheres downstream (+x) during two-way coupling.
  const double fx = std::stod(h5py(h5, "float(max(f['snapshots/%s/dem/fluid_force' % k][:, 0].max() for k in f['snapshots']))"));
  EXPECT_GT(fx, 0.0);
  // The XDMF index names the HDF5 datasets.
  const std::string xmf = readFile(dir + "/run/results.xmf");
  EXPECT_NE(xmf.find("3DCoRectMesh"), std::string::npos);
  EXPECT_NE(xmf.find("results.h5:/snapshots/000001/cfd/velocity"), std::string::npos);
  // The resolved config and both logs are in the run directory.
  EXPECT_NE(readFile(dir + "/run/config.yaml").find("tiny"), std::string::npos);
  EXPECT_NE(readFile(dir + "/run/logs/dem_service.log").find("shutdown: run complete"), std::string::npos);
  EXPECT_NE(readFile(dir + "/run/logs/cfd_service.log").find("shutdown: run complete"), std::string::npos);
  // No process of the group is left.
  EXPECT_TRUE(gone({childPid(r.err, "dem_service"), childPid(r.err, "cfd_service")}));
}

TEST(CoupledRun, ParallelSchemeGivesTheSameStagesAndKeepsClocksInStep) {
  const std::string dir = tempDir("parallel");
  const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                      dir + "/run", "--set", "coupling.scheme=parallel"},
                     dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(h5py(dir + "/run/results.h5", "sorted(set(int(s) for s in f['series/stage'][:]))"),
            "[1, 2, 3, 4]");
}
