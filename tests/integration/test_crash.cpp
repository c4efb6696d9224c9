// Crash safety of the output (docs/output.md, "Crash safety"):
//  * kill -9 of the coupler or of a service at 20 random (seeded) moments of a run with frequent
//    output and checkpoints: every HDF5 file left behind opens and reads completely, results.h5
//    holds at least what status.txt names as the last completed output interval, its series are
//    monotonic, every checkpoint the manifest names has its output on disk; two of the runs are
//    resumed to the end;
//  * RunOutput killed 60 times at random moments while it does nothing but write (so the kills
//    land inside its writes): the file always opens with every snapshot complete, and a run
//    resumed from what is on disk continues it.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <regex>

#include "Process.hpp"
#include "armorflow/coupling/RunOutput.hpp"

using namespace armorflow::testing;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

// One line per run directory: "DIR ok ..." or "DIR BAD: what".
const char* kCheckScript = R"(
import glob, os, sys, h5py, numpy as np, yaml
def read_all(path, problems):
    try:
        with h5py.File(path, 'r') as f:
            def visit(name, obj):
                if isinstance(obj, h5py.Dataset): obj[()]
            f.visititems(visit)
    except Exception as e:
        problems.append('%s: %s' % (os.path.basename(path), e))
for d in sys.argv[1:]:
    problems = []
    status = {}
    if os.path.exists(d + '/status.txt'):
        for line in open(d + '/status.txt'):
            k, _, v = line.partition(': ')
            status[k] = v.strip()
    finished = status.get('state') == 'finished'
    S, R = int(status.get('output_snapshots', 0)), int(status.get('series_rows', 0))
    for p in sorted(glob.glob(d + '/*.h5') + glob.glob(d + '/snapshots/*.h5')): read_all(p, problems)
    n = rows = -1
    if os.path.exists(d + '/results.h5'):
        try:
            f = h5py.File(d + '/results.h5', 'r')
            names = sorted(f['snapshots'])
            n = len(names)
            if names != ['%06d' % i for i in range(n)]: problems.append('snapshot names not 0..n-1')
            for s in names:
                g = f['snapshots'][s]
                g.attrs['time']; g['dem/position'][()]; g['cfd/velocity'][()]
            t = f['series/time'][:] if 'time' in f['series'] else np.zeros(0)
            rows = len(t)
            if not np.all(np.diff(t) > 0): problems.append('series/time not increasing')
            for k in f['series']:
                if len(f['series'][k]) != rows: problems.append('series/%s has %d rows' % (k, len(f['series'][k])))
            if rows and len(f['probes/time']) != rows: problems.append('probes/time rows %d != %d' % (len(f['probes/time']), rows))
        except Exception as e:
            problems.append('results.h5: %s' % e)
    elif S > 0:
        problems.append('results.h5 missing')
    if finished and (n != S or rows != R): problems.append('finished: %d snapshots, %d rows; status %d, %d' % (n, rows, S, R))
    if not finished and not (S <= n <= S + 1 and rows >= R): problems.append('%d snapshots, %d rows; status names %d, %d' % (n, rows, S, R))
    ck = 0
    if os.path.exists(d + '/checkpoints/manifest.yaml'):
        m = yaml.safe_load(open(d + '/checkpoints/manifest.yaml'))
        for e in m['checkpoints']:
            ck += 1
            for p in e['parts']:
                path = '%s/checkpoints/%s/%s' % (d, e['id'], p['file'])
                if not os.path.exists(path) or os.path.getsize(path) != p['bytes']: problems.append(path + ' missing or short')
            if e['step'] > rows: problems.append('%s: its output (%d rows) is not on disk (%d)' % (e['id'], e['step'], rows))
    print(d, 'BAD: ' + '; '.join(problems) if problems else 'ok', 'snapshots %d/%d rows %d/%d checkpoints %d %s' % (n, S, rows, R, ck, 'finished' if finished else 'running'))
)";

std::size_t datasetRows(hid_t loc, const char* path) {
  hid_t d = H5Dopen2(loc, path, H5P_DEFAULT);
  if (d < 0) return static_cast<std::size_t>(-1);
  hid_t sp = H5Dget_space(d);
  hsize_t dims[4] = {0, 0, 0, 0};
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)));
  const herr_t rc = H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  return rc < 0 ? static_cast<std::size_t>(-1) : static_cast<std::size_t>(dims[0]);
}

}  // namespace

TEST(CrashSafety, KillNineOfAnyProcessAtTwentyRandomMomentsLeavesReadableOutput) {
  const std::string dir = tempDir("crash");
  const auto command = [&](const std::string& runDir) {
    return std::vector<std::string>{bin("armorflow"),
                                    "run",
                                    src("tests/integration/configs/tiny.yaml"),
                                    "--out",
                                    runDir,
                                    "--set",
                                    "flow.steps=[{velocity: 0.3, duration: 0.1}]",
                                    "--set",
                                    "output.interval=0.01",
                                    "--set",
                                    "checkpoint.interval=0.04"};
  };
  // The kill moments are drawn within the length of an uninterrupted run, timed here on this
  // machine (≈ 1.5 s on a loaded one, under 1 s on an idle one): so that the kills fall into the
  // runs, not after them, however fast the machine is.
  const auto t0 = std::chrono::steady_clock::now();
  {
    Proc ref = spawn(command(dir + "/reference"), dir + "/reference.out", dir + "/reference.err");
    ASSERT_EQ(waitExit(ref, 60s).value_or(-1), 0) << readFile(dir + "/reference.err");
  }
  const double length =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("an uninterrupted run takes %.2f s: kills between %.2f and %.2f s\n", length,
              0.15 * length, 0.9 * length);
  std::mt19937 rng(20240607);
  std::uniform_real_distribution<double> when(0.15 * length, 0.9 * length);  // s after the start
  const char* victims[] = {"coupler", "dem_service", "cfd_service"};
  std::vector<std::string> runs;
  std::vector<int> codes;
  for (int i = 0; i < 20; ++i) {
    const std::string runDir = dir + "/run" + std::to_string(i);
    const std::string victim = victims[rng() % 3];
    const double delay = when(rng);
    Proc p = spawn(command(runDir), dir + "/out" + std::to_string(i) + ".txt",
                   dir + "/err" + std::to_string(i) + ".txt");
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    const pid_t target = victim == "coupler" ? p.pid : childPid(readFile(p.err), victim);
    if (target > 0) ::kill(target, SIGKILL);
    auto code = waitExit(p, 30s);
    if (!code) {
      killGroup(p);
      ADD_FAILURE() << "run " << i << " did not end within 30 s after killing " << victim;
    }
    codes.push_back(code.value_or(-1));
    // 137: the coupler was killed; 4: it reported the killed child; 0: the run ended first.
    EXPECT_TRUE(codes.back() == 137 || codes.back() == 4 || codes.back() == 0)
        << "run " << i << " (" << victim << " at " << delay << " s): exit " << codes.back() << "\n"
        << readFile(p.err);
    if (victim != "coupler" && codes.back() == 4) {
      EXPECT_NE(readFile(p.err).find(victim + " (pid " + std::to_string(target) +
                                     ") was killed by signal 9"),
                std::string::npos)
          << readFile(p.err);
    }
    runs.push_back(runDir);
  }
  std::string args;
  for (const auto& r : runs) args += " " + r;
  std::ofstream(dir + "/check_all.py") << kCheckScript;
  FILE* pipe = ::popen(("/usr/bin/python3 " + dir + "/check_all.py" + args + " 2>&1").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buf[8192];
  std::string out;
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  ::pclose(pipe);
  std::cout << out;
  int ok = 0;
  for (const auto& r : runs) {
    const auto at = out.find(r + " ");
    ASSERT_NE(at, std::string::npos) << r << " not checked:\n" << out;
    const std::string line = out.substr(at, out.find('\n', at) - at);
    EXPECT_NE(line.find(" ok "), std::string::npos) << line;
    ok += line.find(" ok ") != std::string::npos;
  }
  EXPECT_EQ(ok, 20);
  // Two interrupted runs (the last coupler kill and the last service kill with a checkpoint)
  // continue from their latest checkpoint to the end.
  int resumed = 0;
  for (int want : {137, 4}) {
    for (int i = 19; i >= 0; --i) {
      if (codes[static_cast<std::size_t>(i)] != want ||
          !fs::exists(runs[static_cast<std::size_t>(i)] + "/checkpoints/manifest.yaml"))
        continue;
      const auto r =
          run({bin("armorflow"), "resume", runs[static_cast<std::size_t>(i)]}, dir, 120s);
      EXPECT_EQ(r.code, 0) << r.err;
      // It ends at the end of the schedule: the last row is the final snapshot (end of the flow
      // step), and the series stay increasing across the resume.
      EXPECT_EQ(h5py(runs[static_cast<std::size_t>(i)] + "/results.h5",
                     "bool(np.all(np.diff(f['series/time'][:]) > 0)) and f['series/time'][-1] == "
                     "f['snapshots'][sorted(f['snapshots'])[-1]].attrs['time'][0] and "
                     "f['series/stage'][-1] == 4"),
                "True");
      EXPECT_EQ(std::regex_search(readFile(runs[static_cast<std::size_t>(i)] + "/status.txt"),
                                  std::regex("exit_code: 0\n")),
                true);
      ++resumed;
      break;
    }
  }
  EXPECT_EQ(resumed, 2)
      << "the seeded kills should give a killed coupler and a killed service after a checkpoint";
}

TEST(CrashSafety, RunOutputKilledInsideItsWritesAlwaysLeavesACompleteFile) {
  const std::string dir = tempDir("crash-output");
  armorflow::GridSpec g;
  g.counts = {20, 20, 10};
  constexpr int kRowsPerSnapshot = 50, kKills = 60;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> waitMs(5, 200);  // one interval takes ~40 ms here
  armorflow::coupling::OutputPosition onDisk;
  int midWrite = 0, snapshotsSeen = 0;
  { armorflow::coupling::RunOutput created(dir, "crash", g, "run: {name: crash}\n"); }
  for (int kill = 0; kill < kKills; ++kill) {
    const pid_t pid = ::fork();
    if (pid == 0) {  // the writer: resumes from what is on disk and writes as fast as it can
      try {
        auto out = std::make_unique<armorflow::coupling::RunOutput>(dir, g, onDisk);
        const std::uint64_t n = g.cellCount();
        armorflow::NamedArray vel{
            "velocity", "m/s", "cell", {n, 3}, std::vector<double>(3 * n, 0.5), {}};
        armorflow::NamedArray p{"pressure", "Pa", "cell", {n}, std::vector<double>(n, 1.0), {}};
        armorflow::NamedArray pos{
            "position", "m", "particle", {100, 3}, std::vector<double>(300, 0.1), {}};
        for (std::uint64_t s = onDisk.seriesRows;; s += kRowsPerSnapshot) {
          for (int i = 1; i <= kRowsPerSnapshot; ++i) {
            armorflow::coupling::StepRecord r;
            r.step = s + static_cast<std::uint64_t>(i);
            r.time = 1e-3 * static_cast<double>(r.step);
            out->addStep(r);
          }
          out->writeSnapshot(1e-3 * static_cast<double>(s + kRowsPerSnapshot), s + kRowsPerSnapshot,
                             3, {pos}, {vel, p});
        }
      } catch (...) {
      }
      ::_exit(3);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(waitMs(rng)));
    ::kill(pid, SIGKILL);
    int st = 0;
    ::waitpid(pid, &st, 0);
    ASSERT_TRUE(WIFSIGNALED(st)) << "the writer ended by itself (status " << st << ") at kill "
                                 << kill;
    bool part = false;
    for (const auto& d : {fs::path(dir), fs::path(dir) / "snapshots"})
      for (const auto& e : fs::directory_iterator(d))
        part = part || e.path().extension() == ".part";
    midWrite += part;
    // What is on disk: a complete file whose every snapshot reads, 50 series rows per snapshot.
    hid_t f = H5Fopen((dir + "/results.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0) << "results.h5 does not open after kill " << kill;
    hid_t snaps = H5Gopen2(f, "snapshots", H5P_DEFAULT);
    H5G_info_t info;
    H5Gget_info(snaps, &info);
    const auto n = static_cast<std::size_t>(info.nlinks);
    for (std::size_t i = 0; i < n; ++i) {
      char name[64];
      std::snprintf(name, sizeof name, "%06zu/cfd/velocity", i);
      ASSERT_EQ(datasetRows(snaps, name), 10u) << name << " after kill " << kill;
    }
    const std::size_t rows =
        H5Lexists(f, "series/time", H5P_DEFAULT) > 0 ? datasetRows(f, "series/time") : 0;
    H5Gclose(snaps);
    H5Fclose(f);
    ASSERT_EQ(rows, kRowsPerSnapshot * n) << "after kill " << kill;
    ASSERT_GE(n, static_cast<std::size_t>(onDisk.snapshots))
        << "a completed snapshot was lost at kill " << kill;
    onDisk = {rows, 0, n};
    snapshotsSeen = static_cast<int>(n);
  }
  std::cout << kKills << " kills, " << midWrite << " with a write in progress (a .part file left), "
            << snapshotsSeen << " snapshots on disk at the end\n";
  EXPECT_GT(midWrite, kKills / 4) << "the kills should often land inside writes";
  EXPECT_GT(snapshotsSeen, 20) << "the writer made progress between kills";
  fs::remove_all(dir);
}
