// Solver swap: ArmorFlow's CFD replaced by an independent program that speaks the protocol.
//
// Intended registration (tests/integration/CMakeLists.txt):
//   armorflow_add_test(NAME test_integration_swap SOURCES test_swap.cpp LIBS armorflow::common
//                      LABELS integration TIMEOUT 120)
//   add_dependencies(test_integration_swap armorflow dem_service)
// (LIBS may be left empty: the test only needs the standard library; it runs the executables and
// reads results.h5 through /usr/bin/python3 + h5py.)
//
// Runs `armorflow run tests/integration/configs/swap_analytic.yaml` with
// services.cfd.program = "/usr/bin/python3 <src>/tests/integration/analytic_cfd.py" (the
// "analytic-logwall-py" service: a prescribed rough-bed log-law flow, Schiller-Naumann drag and
// buoyancy) through pre-flow, one-way, two-way and settle, then checks:
//   * exit code 0, and the coupler names the swapped solver ("cfd_service: analytic-logwall-py");
//   * in every two-way snapshot the fluid force the DEM applied to each particle (dem/fluid_force)
//     equals the published formulas evaluated here, independently of the Python code, from the
//     particle's recorded position, velocity, diameter and volume:
//       u_f = U ln(h/z0) / (ln(H/z0) - 1 + z0/H) e_x   (depth mean over the grid height H = U),
//       w = u_f - v,  Re = rho d |w| / mu,  Cd = 24/Re (1 + 0.15 Re^0.687) (Re <= 1000), 0.44 above
//       F = 1/2 rho Cd (pi d^2/4) |w| w - rho V g;
//     tolerance: |F_recorded - F| <= 1 % of |F_drag|. The recorded velocity is the one at the end
//     of the step while the force was computed from the state at its start (one coupling interval,
//     1.5 ms, earlier); for these slowly rolling spheres that lag changes the drag by ~0.2 %.
//     Both drag branches must occur (Re <= 1000 in the 0.3 m/s step, > 1000 in the 1 m/s step);
//   * every probe sample equals the analytic profile at the probe height for that step's inlet
//     velocity (relative 1e-12: the service evaluates the same closed form).
// Runtime: ~5 s (Release, 2 cores).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>
#include "TempDir.hpp"

namespace fs = std::filesystem;

namespace {

std::string readAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  if (rc == -1) return -1;
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + WTERMSIG(rc);
}

// Dumps what the check needs from results.h5 as text lines (h5py; the resolved config is the
// file's "config" attribute, so the physical constants come from the run itself):
//   param rho mu gx gy gz z0 zbed H
//   snap STAGE U N            then N lines: x y z vx vy vz d V Fx Fy Fz
//   probe U z ux uy uz p      one line per probe sample
const char* kDumpScript = R"PY(
import sys, h5py, yaml
f = h5py.File(sys.argv[1], "r")
cfg = yaml.safe_load(f.attrs["config"])
g = f["grid"].attrs
H = g["spacing"][2] * g["counts"][2]
print("param", cfg["fluid"]["density"], cfg["fluid"]["viscosity"], *cfg["gravity"],
      cfg["cfd"].get("roughness", 0.01), g["origin"][2], H)
ser = f["series"]
t, U = ser["time"][:], ser["inlet_velocity"][:]
def inlet(time):
    i = min(range(len(t)), key=lambda k: abs(t[k] - time))
    return U[i]
for name in sorted(f["snapshots"]):
    s = f["snapshots"][name]
    d = s["dem"]
    n = d["position"].shape[0]
    print("snap", int(s.attrs["stage"][0]), repr(float(inlet(s.attrs["time"][0]))), n)
    for p in range(n):
        print(*[repr(float(x)) for x in (*d["position"][p], *d["velocity"][p], d["diameter"][p],
                                         d["volume"][p], *d["fluid_force"][p])])
pr = f["probes"]
z = pr["position"][:, 2]
for k in range(len(pr["time"])):
    for j in range(len(z)):
        print("probe", repr(float(U[k])), repr(float(z[j])), *[repr(float(x)) for x in pr["velocity"][k][j]],
              repr(float(pr["pressure"][k][j])))
)PY";

using V3 = std::array<double, 3>;

double norm(const V3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// Schiller & Naumann (1933) sphere drag coefficient; Newton regime (0.44) above Re = 1000
// (Clift, Grace & Weber 1978).
double cdSchillerNaumann(double re) {
  return re <= 1000.0 ? 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.44;
}

}  // namespace

TEST(SolverSwap, AnalyticCfdDrivesTheDem) {
  const fs::path src = ARMORFLOW_SOURCE_DIR;
  const fs::path bin = fs::path(ARMORFLOW_BINARY_DIR) / "bin";
  const fs::path cfg = src / "tests/integration/configs/swap_analytic.yaml";
  const fs::path cfd = src / "tests/integration/analytic_cfd.py";
  ASSERT_TRUE(fs::exists(bin / "armorflow")) << "build the 'armorflow' target";
  ASSERT_TRUE(fs::exists(bin / "dem_service")) << "build the 'dem_service' target";
  ASSERT_EQ(run("/usr/bin/python3 -c 'import zmq, google.protobuf, yaml, h5py' && protoc --version "
                ">/dev/null"),
            0)
      << "the swapped solver needs Debian packages: apt-get install python3-zmq python3-protobuf "
         "python3-yaml python3-h5py protobuf-compiler";

  const fs::path dir = armorflow::testing::freshTempDir("swap");
  const fs::path runDir = dir / "run";
  std::ostringstream cmdStream;  // (an ostringstream avoids a GCC 12 -Wrestrict false positive)
  cmdStream << "'" << (bin / "armorflow").string() << "' run '" << cfg.string() << "' --out '"
            << runDir.string() << "' --set services.cfd.program=\"/usr/bin/python3 " << cfd.string()
            << "\" > '" << (dir / "stdout").string() << "' 2> '" << (dir / "stderr").string()
            << "'";
  const std::string cmd = cmdStream.str();
  const int rc = run(cmd);
  const std::string err = readAll(dir / "stderr");
  ASSERT_EQ(rc, 0) << cmd << "\n" << err << "\n" << readAll(runDir / "logs/cfd_service.log");
  EXPECT_NE(err.find("cfd_service: analytic-logwall-py"), std::string::npos) << err;
  EXPECT_NE(readAll(runDir / "logs/cfd_service.log").find("analytic-logwall-py"),
            std::string::npos);

  const fs::path script = dir / "dump.py", dump = dir / "dump.txt";
  std::ofstream(script) << kDumpScript;
  ASSERT_EQ(run("/usr/bin/python3 '" + script.string() + "' '" + (runDir / "results.h5").string() +
                "' > '" + dump.string() + "'"),
            0);

  std::ifstream in(dump);
  std::string word;
  double rho = 0, mu = 0, z0 = 0, zbed = 0, H = 0;
  V3 g{};
  std::map<int, int> snapsByStage;
  int checked = 0, lowRe = 0, highRe = 0, probes = 0;
  double worst = 0;
  while (in >> word) {
    if (word == "param") {
      in >> rho >> mu >> g[0] >> g[1] >> g[2] >> z0 >> zbed >> H;
    } else if (word == "snap") {
      int stage = 0;
      double U = 0;
      std::size_t n = 0;
      in >> stage >> U >> n;
      ++snapsByStage[stage];
      for (std::size_t p = 0; p < n; ++p) {
        V3 x, v, F;
        double d = 0, vol = 0;
        in >> x[0] >> x[1] >> x[2] >> v[0] >> v[1] >> v[2] >> d >> vol >> F[0] >> F[1] >> F[2];
        if (stage != 3) continue;  // two-way only
        ASSERT_GT(rho, 0) << "no parameters before the snapshots";
        const double M = std::log(H / z0) - 1.0 + z0 / H;
        const double h = x[2] - zbed;
        const double uf = h > z0 ? U * std::log(h / z0) / M : 0.0;
        const V3 w{uf - v[0], -v[1], -v[2]};
        const double re = rho * d * norm(w) / mu;
        const double k = 0.5 * rho * cdSchillerNaumann(re) * (M_PI * d * d / 4.0) * norm(w);
        const V3 drag{k * w[0], k * w[1], k * w[2]};
        V3 diff;
        for (int c = 0; c < 3; ++c) diff[c] = F[c] - (drag[c] - rho * vol * g[c]);
        ASSERT_GT(norm(drag), 0.0);
        ASSERT_GT(norm(F), 0.0) << "the DEM received no fluid force in a two-way step";
        EXPECT_LE(norm(diff), 0.01 * norm(drag))
            << "particle " << p << " at z = " << x[2] << " m, U = " << U << " m/s, Re = " << re
            << ": recorded (" << F[0] << ", " << F[1] << ", " << F[2] << ") N, formula drag ("
            << drag[0] << ", " << drag[1] << ", " << drag[2] << ") N + buoyancy "
            << -rho * vol * g[2] << " N";
        worst = std::max(worst, norm(diff) / norm(drag));
        (re <= 1000.0 ? lowRe : highRe)++;
        ++checked;
      }
    } else if (word == "probe") {
      double U = 0, z = 0, p = 0;
      V3 u;
      in >> U >> z >> u[0] >> u[1] >> u[2] >> p;
      const double M = std::log(H / z0) - 1.0 + z0 / H;
      const double h = z - zbed;
      const double expect = h > z0 ? U * std::log(h / z0) / M : 0.0;
      EXPECT_NEAR(u[0], expect, 1e-12 * std::max(1.0, std::fabs(expect)));
      EXPECT_EQ(u[1], 0.0);
      EXPECT_EQ(u[2], 0.0);
      EXPECT_EQ(p, 0.0);
      ++probes;
    }
  }
  for (int stage : {1, 2, 3, 4})
    EXPECT_GT(snapsByStage[stage], 0) << "no snapshot in stage " << stage;
  EXPECT_GE(checked, 8);
  EXPECT_GT(lowRe, 0) << "no two-way sample in the Schiller-Naumann branch (Re <= 1000)";
  EXPECT_GT(highRe, 0) << "no two-way sample in the Newton branch (Re > 1000)";
  EXPECT_GT(probes, 0);
  std::printf(
      "checked %d particle forces (%d with Re <= 1000, %d above), worst |dF|/|F_drag| = "
      "%.2e; %d probe samples\n",
      checked, lowRe, highRe, worst, probes);
  if (!HasFailure()) fs::remove_all(dir);
}
