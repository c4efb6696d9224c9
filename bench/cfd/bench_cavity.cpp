// Benchmark: lid-driven cavity to steady state (2D Re 1000 129^2 vs Ghia; 3D Re 100 64^3).
// usage: bench_cavity [--case 2d|3d] [--re R] [--n N] [--solver NAME] [--scheme NAME]
//                     [--tol T] [--alpha A] [--simple] [--threads T]
// Prints one "RESULT key=value ..." line for bench/cfd/run_cavity.sh.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "CavityCase.hpp"
#include "armorflow/cfd/FlowSolver.hpp"

using namespace armorflow;
using namespace armorflow::cfd;

int main(int argc, char** argv) {
  std::string kase = "2d", solver = "mgcg", scheme = "quick";
  int Re = -1, n = -1, maxIter = 20000;
  double tol = 1e-6, alpha = 0.9, prel = 0.05;
  int sweeps = 2;
  bool simple = false, verbose = false;
  for (int i = 1; i < argc; ++i) {
    auto arg = [&](const char* k) { return std::strcmp(argv[i], k) == 0 && i + 1 < argc; };
    if (arg("--case"))
      kase = argv[++i];
    else if (arg("--re"))
      Re = std::atoi(argv[++i]);
    else if (arg("--n"))
      n = std::atoi(argv[++i]);
    else if (arg("--solver"))
      solver = argv[++i];
    else if (arg("--scheme"))
      scheme = argv[++i];
    else if (arg("--tol"))
      tol = std::atof(argv[++i]);
    else if (arg("--alpha"))
      alpha = std::atof(argv[++i]);
    else if (arg("--sweeps"))
      sweeps = std::atoi(argv[++i]);
    else if (arg("--prel"))
      prel = std::atof(argv[++i]);
    else if (arg("--maxiter"))
      maxIter = std::atoi(argv[++i]);
    else if (arg("--threads"))
      omp_set_num_threads(std::atoi(argv[++i]));
    else if (std::strcmp(argv[i], "--simple") == 0)
      simple = true;
    else if (std::strcmp(argv[i], "--verbose") == 0)
      verbose = true;
    else {
      std::fprintf(stderr, "unknown argument %s\n", argv[i]);
      return 1;
    }
  }
  const bool three = kase == "3d";
  if (Re < 0) Re = three ? 100 : 1000;
  if (n < 0) n = three ? 64 : 129;
  CfdSettings s = cavity::settings(Re);
  s.pressureSolver = solver;
  s.convectionScheme = scheme;
  s.velocityRelaxation = alpha;
  s.momentumSweeps = sweeps;
  s.pressureRelTol = prel;
  if (simple) {
    s.simplec = false;
    s.velocityRelaxation = 0.7;
    s.pressureRelaxation = 0.3;
  }
  const GridSpec g = three ? cavity::grid3d(n) : cavity::grid2d(n);
  FlowSolver f(s, g);
  const auto t0 = std::chrono::steady_clock::now();
  const SteadyReport r = f.solveSteady(maxIter, tol);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double emax = -1, erms = -1;
  std::string worst = "-";
  const char* shared = std::getenv("ARMORFLOW_SHARED_DIR");
  const std::string sharedDir = shared ? shared : ARMORFLOW_SHARED_DIR;
  if (!three && (Re == 100 || Re == 1000)) {
    const auto e = cavity::compare(f, cavity::readGhia(sharedDir, Re), 1.0, verbose);
    emax = e.max;
    erms = e.rms;
    worst = e.worst;
  }
  const double cups = static_cast<double>(g.cellCount()) * r.iterations / wall;
  std::printf(
      "RESULT case=%s re=%d n=%d solver=%s scheme=%s threads=%d converged=%d iterations=%d "
      "wall_s=%.3f ms_per_iter=%.3f pressure_iters=%ld mom_res=%.3e cont_res=%.3e "
      "max_div=%.3e ghia_max=%.5f ghia_rms=%.5f worst=%s cell_updates_per_s=%.3e\n",
      kase.c_str(), Re, n, solver.c_str(), scheme.c_str(), omp_get_max_threads(),
      r.converged ? 1 : 0, r.iterations, wall, 1e3 * wall / r.iterations, r.pressureIterations,
      r.momentumResidual, r.continuityResidual, f.maxDivergence(), emax, erms, worst.c_str(), cups);
  return r.converged ? 0 : 2;
}
