// bench_bed32k: the bed32k peer case (shared/peers/dem/bed32k.liggghts) on ArmorFlow's engine.
// 32000 spheres r = 0.005 m, ρ = 2500 kg/m³, kn = kt = 1e4 N/m, damping ratio 0.4, μ = 0.5,
// dt = 5e-5 s, 0.4 × 0.4 m box of 5 planes, lattice start with a uniform random velocity of width
// 0.2 m/s; settle 40000 steps, then time 5000 steps. The settled state is kept in memory
// (Scene::save) and every timed run restores it, so 1 and 2 threads time the same bed (results do
// not depend on the thread count).
//
// LIGGGHTS applies γ = 3127 1/s to m_eff, which is β = 0.4 for sphere–sphere contacts (m_eff = m/2)
// but β = 0.4·√2 for sphere–wall (m_eff = m): the wall set uses that so the two runs match.
//
//   bench_bed32k [--clumps] [--threads "1 2"] [--settle 40000] [--timed 5000] [--reps 3]
//                [--state FILE]   (reuse the settled state in FILE if it exists, else write it)
// Prints "RESULT <case> threads=T seconds=S pstep_per_s=P ..." per timed run.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "armorflow/dem/DemModel.hpp"

using namespace armorflow::dem;

namespace {

DemSettings bed32kSettings(bool clumps, int threads) {
  DemSettings s;
  s.scenario = "lattice_bed";
  s.gravity = Vec3(0, 0, -9.81);
  s.stone = ContactParams{1.0e4, 1.0e4, 0.5, 0.4, 0.4, 0.0};
  const double betaWall = 0.4 * std::sqrt(2.0);
  s.wall = ContactParams{1.0e4, 1.0e4, 0.5, betaWall, betaWall, 0.0};
  s.timeStep = 5.0e-5;
  s.skin = 0.002;  // LIGGGHTS: neighbor 0.002 bin
  s.threads = threads;
  s.seed = 4928461;
  LatticeBedSpec& L = s.latticeBed;  // defaults are bed32k: 20 × 20 × 80 sites
  if (clumps) {
    // 16000 dimers of two r = 0.005 m balls 0.005 m apart (32000 balls), sites 0.02 m apart.
    L.counts = {20, 20, 40};
    L.spacing = Vec3(0.02, 0.02, 0.02);
    L.origin = Vec3(0.01, 0.01, 0.01);
    L.clumpBalls = {BallSpec{Vec3(-0.0025, 0, 0), 0.005}, BallSpec{Vec3(0.0025, 0, 0), 0.005}};
  }
  return s;
}

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

int main(int argc, char** argv) {
  bool clumps = false;
  std::vector<int> threads{1, 2};
  long settle = 40000, timed = 5000;
  int reps = 3;
  std::string stateFile;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "missing value after %s\n", a.c_str());
        std::exit(1);
      }
      return argv[++i];
    };
    if (a == "--clumps") {
      clumps = true;
    } else if (a == "--threads") {
      threads.clear();
      std::istringstream in(next());
      for (int t; in >> t;) threads.push_back(t);
    } else if (a == "--settle") {
      settle = std::stol(next());
    } else if (a == "--timed") {
      timed = std::stol(next());
    } else if (a == "--reps") {
      reps = std::stoi(next());
    } else if (a == "--state") {
      stateFile = next();
    } else {
      std::fprintf(stderr,
                   "usage: bench_bed32k [--clumps] [--threads \"1 2\"] [--settle N] [--timed N] "
                   "[--reps N] [--state FILE]\n");
      return 1;
    }
  }
  const char* name = clumps ? "bed32k_dimers" : "bed32k";
  int maxThreads = 1;
  for (int t : threads) maxThreads = std::max(maxThreads, t);

  // Phase 1: settle (untimed for the comparison, reported anyway).
  DemModel model(bed32kSettings(clumps, maxThreads));
  const std::size_t nBalls = model.balls().size();
  std::printf("# %s: %zu bodies, %zu balls, dt %.3g s (critical with safety 0.2: %.3g s)\n", name,
              model.bodyCount(), nBalls, model.timeStep(), model.criticalTimeStep());
  std::string settled;
  if (std::ifstream cached(stateFile, std::ios::binary); !stateFile.empty() && cached) {
    std::stringstream buffer;
    buffer << cached.rdbuf();
    settled = buffer.str();
    std::printf("# settled state read from %s\n", stateFile.c_str());
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    model.advance(settle);
    const auto t1 = std::chrono::steady_clock::now();
    const auto& rep = model.scene().lastContacts();
    std::printf(
        "# settle %ld steps on %d threads: %.2f s, %ld list builds, %.3f contacts/ball "
        "(ball-ball, both sides counted)\n",
        settle, maxThreads, seconds(t0, t1), model.scene().neighbors().buildCount(),
        2.0 * static_cast<double>(rep.contacts) / static_cast<double>(nBalls));
    std::stringstream state;
    model.save(state);
    settled = state.str();
    if (!stateFile.empty()) std::ofstream(stateFile, std::ios::binary) << settled;
  }
  std::fflush(stdout);

  // Phase 2: timed, from the same settled state for every thread count and repeat.
  for (int t : threads) {
    for (int r = 0; r < reps; ++r) {
      DemSettings s = bed32kSettings(clumps, t);
      DemModel m(s);
      std::istringstream in(settled);
      m.restore(in);
      const long builds0 = m.scene().neighbors().buildCount();
      const auto a = std::chrono::steady_clock::now();
      m.advance(timed);
      const auto b = std::chrono::steady_clock::now();
      const double sec = seconds(a, b);
      double ke = 0.0, vmax = 0.0;
      for (const auto& body : m.bodies()) {
        ke += 0.5 * body.mass * body.velocity.squaredNorm();
        vmax = std::max(vmax, body.velocity.norm());
      }
      std::printf(
          "RESULT %s threads=%d rep=%d balls=%zu steps=%ld seconds=%.4f pstep_per_s=%.4e "
          "pstep_per_s_per_core=%.4e builds=%ld contacts_per_ball=%.3f KE=%.3e vmax=%.2e\n",
          name, t, r + 1, nBalls, timed, sec, static_cast<double>(nBalls * timed) / sec,
          static_cast<double>(nBalls * timed) / sec / t,
          m.scene().neighbors().buildCount() - builds0,
          2.0 * static_cast<double>(m.scene().lastContacts().contacts) /
              static_cast<double>(nBalls),
          ke, vmax);
      std::fflush(stdout);
    }
  }
  return 0;
}
