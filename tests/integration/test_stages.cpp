// The real executables on loopback (ipc), through all stages: pre-flow, one-way, two-way, settle.
#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <sstream>

#include "Process.hpp"

using namespace armorflow::testing;

namespace {
// Writes a Python check (h5py, numpy) to DIR/check.py and runs it with `args`.
Result pythonCheck(const std::string& dir, const std::string& script,
                   std::vector<std::string> args) {
  {
    std::ofstream py(dir + "/check.py");
    py << script;
  }
  args.insert(args.begin(), {"/usr/bin/python3", dir + "/check.py"});
  return run(args, dir);
}
}  // namespace

TEST(CoupledRun, AllStagesOnLoopbackWriteReadableResults) {
  const std::string dir = tempDir("stages");
  const auto r = run(
      {bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out", dir + "/run"},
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
  const double fx = std::stod(h5py(
      h5, "float(max(f['snapshots/%s/dem/fluid_force' % k][:, 0].max() for k in f['snapshots']))"));
  EXPECT_GT(fx, 0.0);
  // The XDMF index names the HDF5 datasets.
  const std::string xmf = readFile(dir + "/run/results.xmf");
  EXPECT_NE(xmf.find("3DCoRectMesh"), std::string::npos);
  EXPECT_NE(xmf.find("results.h5:/snapshots/000001/cfd/velocity"), std::string::npos);
  // The resolved config and both logs are in the run directory.
  EXPECT_NE(readFile(dir + "/run/config.yaml").find("tiny"), std::string::npos);
  EXPECT_NE(readFile(dir + "/run/logs/dem_service.log").find("shutdown: run complete"),
            std::string::npos);
  EXPECT_NE(readFile(dir + "/run/logs/cfd_service.log").find("shutdown: run complete"),
            std::string::npos);
  // At the default level (info) no debug line is written.
  EXPECT_EQ(readFile(dir + "/run/logs/cfd_service.log").find(" debug "), std::string::npos);
  // No process of the group is left.
  EXPECT_TRUE(gone({childPid(r.err, "dem_service"), childPid(r.err, "cfd_service")}));
}

// --log-level debug of the coupler reaches the services it launches (ARMORFLOW_LOG_LEVEL): the
// CFD logs every outer iteration of its time steps with both residuals.
TEST(CoupledRun, LogLevelDebugReachesTheLaunchedServices) {
  const std::string dir = tempDir("debuglog");
  const auto r = run({bin("armorflow"), "--log-level", "debug", "run",
                      src("tests/integration/configs/tiny.yaml"), "--out", dir + "/run"},
                     dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string cfd = readFile(dir + "/run/logs/cfd_service.log");
  EXPECT_NE(cfd.find(" debug   cfd"), std::string::npos) << cfd.substr(0, 2000);
  EXPECT_NE(cfd.find(" outer 1: momentum "), std::string::npos) << cfd.substr(0, 2000);
  EXPECT_NE(cfd.find(" continuity "), std::string::npos);
}

// An unknown level is refused before anything starts, by the coupler and by a service, naming
// the option and the value.
TEST(CommandLine, UnknownLogLevelIsRefusedNamingTheOptionAndTheValue) {
  const std::string dir = tempDir("badlevel");
  const auto a = run({bin("armorflow"), "--log-level", "loud", "check",
                      src("tests/integration/configs/tiny.yaml")},
                     dir);
  EXPECT_EQ(a.code, 1) << a.err;  // bad command line (README, exit codes)
  EXPECT_NE(a.err.find("--log-level"), std::string::npos) << a.err;
  EXPECT_NE(a.err.find("loud"), std::string::npos) << a.err;
  const auto s = run(
      {bin("cfd_service"), "--listen", "ipc://" + dir + "/x.sock", "--log-level", "verbose"}, dir);
  EXPECT_EQ(s.code, 1) << s.err;
  EXPECT_NE(s.err.find("--log-level"), std::string::npos) << s.err;
  EXPECT_NE(s.err.find("verbose"), std::string::npos) << s.err;
}

// The parallel scheme: both solvers advance at once and the DEM takes the forces of the previous
// coupling step. So in each two-way stage the DEM's first step is staggered (no forces yet) and
// its second step applies exactly the forces of the first (the CFD's forces of step 1, computed
// with the DEM's state before it), while from then on every step's forces are new. The staggered
// scheme applies new forces in every step. Checked on the fluid force the DEM reports in a
// snapshot after every coupling step.
TEST(CoupledRun, ParallelSchemeGivesTheSameStagesAndLagsTheForcesByOneStep) {
  for (const std::string scheme : {"parallel", "staggered"}) {
    SCOPED_TRACE(scheme);
    const std::string dir = tempDir("lag-" + scheme);
    const auto r =
        run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
             dir + "/run", "--set", "coupling.scheme=" + scheme, "--set", "output.interval=1e-5"},
            dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string h5 = dir + "/run/results.h5";
    EXPECT_EQ(h5py(h5, "sorted(set(int(s) for s in f['series/stage'][:]))"), "[1, 2, 3, 4]");
    const auto c = pythonCheck(
        dir,
        "import sys, h5py, numpy as np\n"
        "f = h5py.File(sys.argv[1], 'r'); out = []\n"
        "snaps = [f['snapshots'][k] for k in sorted(f['snapshots'])]\n"
        "two = [s for s in snaps if int(s.attrs['stage'][0]) == 3]\n"
        "for a, b in zip(two, two[1:]):\n"
        "    if float(b.attrs['time'][0]) - float(a.attrs['time'][0]) < 1e-9: continue  # "
        "step-end copy\n"
        "    out.append(int(np.array_equal(a['dem/fluid_force'][:], "
        "b['dem/fluid_force'][:])))\n"
        "print(len(two), sum(out), ''.join(map(str, out)))\n",
        {h5});
    ASSERT_EQ(c.code, 0) << c.err;
    std::istringstream out(c.out);
    int snaps = 0, repeats = -1;
    std::string pattern;
    out >> snaps >> repeats >> pattern;
    ASSERT_FALSE(out.fail()) << c.out;
    EXPECT_GT(snaps, 20) << c.out;
    // Two two-way stages (two flow steps): in the parallel scheme one repeat at each stage's start.
    EXPECT_EQ(repeats, scheme == "parallel" ? 2 : 0) << c.out;
    if (scheme == "parallel") {
      EXPECT_EQ(pattern.rfind("10", 0), 0u)
          << "the repeat must be the stage's second step: " << c.out;
    }
  }
}

// The one-way load ramp (coupling.one_way.ramp, Advance.load_factor): the DEM applies
// lambda(t) = (1 - cos(pi t / T))/2 of the frozen flow's loads, t from the stage start. With drag
// and the pressure-gradient force off, the only load is buoyancy rho V |g| (z), which does not
// depend on the particles' motion, so each one-way snapshot's fluid force must be exactly
// lambda(t) rho V |g|, and the stage must end at the full load.
TEST(CoupledRun, OneWayLoadRampRaisesTheFluidLoadsOnTheDemAlongAHalfCosine) {
  const std::string dir = tempDir("ramp");
  const auto r =
      run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
           dir + "/run", "--set", "flow.steps=[{velocity: 0.3, duration: 0.02}]", "--set",
           "coupling.one_way.duration=0.1", "--set", "coupling.one_way.ramp=0.08", "--set",
           "coupling.forces.drag.correction_factor=0", "--set",
           "coupling.forces.pressure_gradient.enabled=false", "--set", "output.interval=0.005"},
          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE((r.out + r.err).find("rise from 0 to full over 0.08 s"), std::string::npos) << r.err;
  const std::string h5 = dir + "/run/results.h5";
  // t0: the end of the pre-flow = the start of the one-way stage.
  const auto c = pythonCheck(
      dir,
      "import sys, h5py, numpy as np\n"
      "f = h5py.File(sys.argv[1], 'r')\n"
      "st = f['series/stage'][:]; t = f['series/time'][:]; i = int(np.argmax(st == 2)); t0 = "
      "t[i - 1]\n"
      "rows = []\n"
      "for k in f['snapshots']:\n"
      "    s = f['snapshots'][k]\n"
      "    if int(s.attrs['stage'][0]) != 2: continue\n"
      "    tt = float(s.attrs['time'][0]) - t0; lam = 0.5 * (1 - np.cos(np.pi * min(tt, 0.08) "
      "/ 0.08))\n"
      "    full = 1000 * 9.81 * s['dem/volume'][:]\n"
      "    rows.append((lam, float(np.abs(s['dem/fluid_force'][:, 2] - lam * full).max()),\n"
      "                 float(np.abs(s['dem/fluid_force'][:, :2]).max())))\n"
      "print(len(rows), sum(1 for x in rows if 0.05 < x[0] < 0.95), max(x[1] for x in rows),\n"
      "      max(x[2] for x in rows), rows[-1][0])\n",
      {h5});
  ASSERT_EQ(c.code, 0) << c.err;
  std::istringstream out(c.out);
  int n = 0, inside = 0;
  double errZ = 1, maxXY = 1, last = 0;
  out >> n >> inside >> errZ >> maxXY >> last;
  EXPECT_GE(n, 10) << "one-way snapshots";
  EXPECT_GE(inside, 5) << "snapshots inside the ramp (0.05 < lambda < 0.95)";
  EXPECT_LT(errZ, 1e-12) << "N: fluid force z - lambda rho V |g|";  // rho V |g| = 0.33 N
  EXPECT_LT(maxXY, 1e-15) << "N: no horizontal load with drag and pressure gradient off";
  EXPECT_EQ(last, 1.0) << "the stage ends at the full load";
}

// The wall-time split (status.txt, /series/*_wall_time): a step's exchange is its wall beyond the
// critical path of the solvers' own compute. A request to one solver costs its wall minus its
// compute; both at once (the held stages, the parallel scheme) cost the wall minus the slower
// one's compute. So each step's exchange plus the compute on its critical path fits in the wall
// between two series rows, and the summary's figures are the sums of the series. An output
// after every step keeps each request in its own step: a request sent ahead (mayPipeline) starts
// computing before its step, and that head start is not in the step's wall (the coupler takes it
// off the critical path, docs/coupler.md).
TEST(CoupledRun, ExchangeIsTheWallBeyondTheSolversComputeOnTheCriticalPath) {
  for (const std::string scheme : {"staggered", "parallel"}) {
    SCOPED_TRACE(scheme);
    const std::string dir = tempDir("timing-" + scheme);
    const auto r =
        run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
             dir + "/run", "--set", "coupling.scheme=" + scheme, "--set", "output.interval=1e-5"},
            dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto c = pythonCheck(
        dir,
        "import sys, h5py, numpy as np\n"
        "f = h5py.File(sys.argv[1] + '/results.h5', 'r'); s = f['series']\n"
        "st = {l.split(': ')[0]: l.split(': ')[1] for l in open(sys.argv[1] + "
        "'/status.txt').read().splitlines()}\n"
        "a, b, e = (s[k][:] for k in ('dem_compute_wall_time', 'cfd_compute_wall_time', "
        "'exchange_wall_time'))\n"
        "assert all(s[k].attrs['unit'].decode() == 's' for k in ('dem_compute_wall_time', "
        "'cfd_compute_wall_time', 'exchange_wall_time'))\n"
        "assert np.all(np.isfinite(e)) and np.all(e >= 0) and np.all(a > 0) and np.all(b > 0)\n"
        "dw = np.diff(s['wall_time'][:]); stage = s['stage'][1:]\n"
        // one request after the other: the staggered scheme's two-way steps
        "serial = (stage == 3) if sys.argv[2] == 'staggered' else np.zeros(len(dw), bool)\n"
        "path = np.where(serial, a[1:] + b[1:], np.maximum(a[1:], b[1:]))\n"
        "print(int(np.sum(e[1:] + path > dw + 1e-6)), int(serial.sum()),\n"
        "      abs(e.sum() - float(st['exchange_seconds'])) / max(e.sum(), 1e-9),\n"
        "      abs(a.sum() - float(st['dem_compute_seconds'])) / a.sum(),\n"
        "      abs(b.sum() - float(st['cfd_compute_seconds'])) / b.sum(), len(e),\n"
        // the codec's CPU time is part of its wall (6 digits each)
        "      int(0 < float(st['coupler_codec_cpu_seconds']) <= "
        "float(st['coupler_codec_seconds']) * (1 + 1e-5)))\n",
        {dir + "/run", scheme});
    ASSERT_EQ(c.code, 0) << c.err;
    std::istringstream out(c.out);
    int overrun = -1, serial = -1, rows = 0, codecCpuWithinWall = 0;
    double exch = 1, dem = 1, cfd = 1;
    out >> overrun >> serial >> exch >> dem >> cfd >> rows >> codecCpuWithinWall;
    ASSERT_FALSE(out.fail()) << c.out;
    EXPECT_EQ(overrun, 0) << "steps whose exchange + critical-path compute exceed their wall";
    if (scheme == "staggered") {
      EXPECT_GT(serial, 10);
    }
    EXPECT_GT(rows, 50);
    // status.txt prints 6 significant digits
    EXPECT_LT(exch, 1e-5);
    EXPECT_LT(dem, 1e-5);
    EXPECT_LT(cfd, 1e-5);
    EXPECT_EQ(codecCpuWithinWall, 1)
        << "coupler_codec_cpu_seconds not in (0, coupler_codec_seconds]";
  }
}

// The parallel scheme sends the next two-way request of the solver that replied first as soon
// as its data are in, before the other solver's reply (Conductor: mayPipeline), when no output or
// checkpoint comes between the two steps. The data flow is the same, so the results must be the
// same bit for bit as those of a run whose output after every step keeps every request in its
// own step. Runs the tiny case both ways with `sets` and returns the requests sent ahead in the
// pipelined run: {DEM, CFD}.
namespace {
std::array<int, 2> pipelinedRunEqualsUnpipelined(const std::string& dir,
                                                 const std::vector<std::string>& sets) {
  std::string ahead[2][2];
  const char* intervals[2] = {"1e-5", "10"};
  for (int i = 0; i < 2; ++i) {
    std::vector<std::string> args{bin("armorflow"),
                                  "run",
                                  src("tests/integration/configs/tiny.yaml"),
                                  "--out",
                                  dir + "/run" + std::to_string(i),
                                  "--set",
                                  "coupling.scheme=parallel",
                                  "--set",
                                  std::string("output.interval=") + intervals[i]};
    for (const auto& kv : sets) args.insert(args.end(), {"--set", kv});
    const auto r = run(args, dir);
    EXPECT_EQ(r.code, 0) << r.err;
    const std::string st = readFile(dir + "/run" + std::to_string(i) + "/status.txt");
    for (int k = 0; k < 2; ++k) {
      const std::string key = std::string(k == 0 ? "dem" : "cfd") + "_requests_sent_ahead: ";
      const auto p = st.find(key);
      EXPECT_NE(p, std::string::npos) << st;
      if (p != std::string::npos)
        ahead[i][k] = st.substr(p + key.size(), st.find('\n', p) - p - key.size());
    }
  }
  EXPECT_EQ(ahead[0][0], "0") << "an output after every step leaves nothing to send ahead";
  EXPECT_EQ(ahead[0][1], "0") << "an output after every step leaves nothing to send ahead";
  const auto c = pythonCheck(
      dir,
      "import sys, h5py, numpy as np\n"
      "a, b = (h5py.File(p, 'r') for p in sys.argv[1:3])\n"
      "bad = [k for k in a['series'] if not k.endswith('wall_time') and not "
      "np.array_equal(a['series'][k][:], b['series'][k][:], equal_nan=True)]\n"
      "ta = {float(s.attrs['time'][0]): s for s in a['snapshots'].values()}\n"
      "tb = {float(s.attrs['time'][0]): s for s in b['snapshots'].values()}\n"
      "common = sorted(set(ta) & set(tb))\n"
      "for t in common:\n"
      "    for g in ('dem', 'cfd'):\n"
      "        for n in ta[t][g]:\n"
      "            if not np.array_equal(ta[t][g][n][()], tb[t][g][n][()]): bad.append('%s/%s "
      "at %g' % "
      "(g, n, t))\n"
      "print(len(common), len(bad), bad[:5])\n",
      {dir + "/run0/results.h5", dir + "/run1/results.h5"});
  EXPECT_EQ(c.code, 0) << c.err;
  std::istringstream out(c.out);
  int common = 0, bad = -1;
  out >> common >> bad;
  EXPECT_GE(common, 3) << c.out;  // the run's start and each flow step's end
  EXPECT_EQ(bad, 0) << c.out;
  return {std::stoi("0" + ahead[1][0]), std::stoi("0" + ahead[1][1])};
}
}  // namespace

// Stiff contacts (kn = 1e8 N/m) make the DEM's steps here about 15x the CFD's, so the CFD's reply
// comes first and the DEM's requests go ahead.
TEST(CoupledRun, ParallelSchemeSendsTheDemsNextRequestAheadWithTheSameResults) {
  const auto ahead = pipelinedRunEqualsUnpipelined(
      tempDir("ahead"), {"dem.contact.stone.kn=1e8", "dem.contact.stone.ks=1e8",
                         "dem.contact.wall.kn=1e8", "dem.contact.wall.ks=1e8"});
  EXPECT_GT(ahead[0], 20) << "of about 58 two-way steps that may go ahead";
}

// The tiny case's own soft contacts (kn = 1e5 N/m) make the DEM's steps a fraction of the
// CFD's, so the DEM's reply comes first and the CFD's requests go ahead with the DEM's state.
TEST(CoupledRun, ParallelSchemeSendsTheCfdsNextRequestAheadWithTheSameResults) {
  const auto ahead = pipelinedRunEqualsUnpipelined(tempDir("cfd-ahead"), {});
  EXPECT_GT(ahead[1], 20) << "of about 58 two-way steps that may go ahead";
}

// The default scenario's second pre-flow raises the inlet from 1.0 to 1.7 m/s at once. With ten
// stable steps per request the CFD once sub-stepped the whole request with the step it had at the
// request's start, the jet over the slope outran it, and the flow diverged within 0.13 s (a face
// velocity of -18 m/s at the bed). The CFD now takes its stable step anew before each sub-step.
TEST(CoupledRun, PreflowRequestsOfTenStableStepsStayStableWhenTheInletRisesAtOnce) {
  const std::string dir = tempDir("preflow-jump");
  const auto r =
      run({bin("armorflow"), "run", src("configs/default.yaml"), "--out", dir + "/run", "--set",
           "coupling.preflow.max_time=1.0", "--set", "coupling.preflow.min_time=0", "--set",
           "coupling.preflow.steps_per_request=10", "--set",
           "flow.steps=[{velocity: 1.0, duration: 0.05}, {velocity: 1.7, duration: "
           "0.05}]",
           "--set", "flow.settle_duration=0.02"},
          dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("run complete"), std::string::npos) << r.out;
  EXPECT_EQ(h5py(dir + "/run/results.h5", "int(np.sum(f['series/stage'][:] == 3))"), "46")
      << "both two-way stages ran (23 coupling steps of 2.2 ms each)";
}

// coupling.preflow.steps_per_request = 5: each pre-flow request spans five of the CFD's stable
// steps (the CFD sub-steps, one exchange per request), so the pre-flow makes a fifth of the
// requests (series rows). The CFD takes each sub-step as the coupler takes a pre-flow step (its
// stable step now, at most the stable step of the fastest flow step) and puts the held bed's drag
// on the flow of each sub-step, so the flow is the one of a request per stable step to round-off:
// compared at the end of pre-flows of a fixed 0.75 s (measured 4e-16).
TEST(CoupledRun, PreflowRequestsSpanSeveralCfdStepsAndDevelopTheSameFlow) {
  const std::string dir = tempDir("preflow-batch");
  for (const char* k : {"1", "5"}) {
    const auto r = run({bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"),
                        "--out", dir + "/run" + k, "--set", "coupling.preflow.max_time=0.75",
                        "--set", "coupling.preflow.min_time=0.75", "--set",
                        std::string("coupling.preflow.steps_per_request=") + k},
                       dir);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  // The CFD names its sub-step counts only outside the pre-flow (where they mean a slow CFD).
  EXPECT_EQ(readFile(dir + "/run5/logs/cfd_service.log").find("5 sub-steps per coupling step"),
            std::string::npos);
  const auto c = pythonCheck(
      dir,
      "import sys, h5py, numpy as np\n"
      "a, b = (h5py.File(p, 'r') for p in sys.argv[1:3])\n"
      "def pre(f):\n"
      "    st = f['series/stage'][:]; t = f['series/time'][:]; p = f['probes/velocity'][:]\n"
      "    m = st == 1; ends = np.where(m & ~np.append(m[1:], False))[0]\n"
      "    return int(m.sum()), float(np.median(np.diff(t[m]))), t[ends], "
      "np.linalg.norm(p[ends], axis=2)\n"
      "na, da, ta, sa = pre(a); nb, db, tb, sb = pre(b)\n"
      "print(na, nb, db / da, len(ta), float(np.abs(tb - ta).max()), "
      "float(np.abs(sb - sa).max() / sa.min()))\n",
      {dir + "/run1/results.h5", dir + "/run5/results.h5"});
  ASSERT_EQ(c.code, 0) << c.err;
  std::istringstream out(c.out);
  int na = 0, nb = 0, ends = 0;
  double ratio = 0, dt = 1, rel = 1;
  out >> na >> nb >> ratio >> ends >> dt >> rel;
  ASSERT_FALSE(out.fail()) << c.out;
  EXPECT_GT(na, 50) << c.out;
  // Each of the two pre-flows rounds its last request up: at most one more each.
  EXPECT_GE(nb, na / 5) << c.out;
  EXPECT_LE(nb, na / 5 + 2) << c.out;
  EXPECT_NEAR(ratio, 5.0, 5e-9) << "pre-flow rows are five stable steps apart";
  EXPECT_EQ(ends, 2) << c.out;
  EXPECT_LT(dt, 1e-12) << "both pre-flows end at their fixed length";
  EXPECT_LT(rel, 1e-12) << "probe speeds at each pre-flow's end, relative: " << c.out;
}
