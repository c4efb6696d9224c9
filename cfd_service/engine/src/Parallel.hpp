#pragma once
// Deterministic parallel reductions: the range is split into one fixed chunk per thread and the
// partial sums are added in chunk order, so results do not depend on thread timing (needed for
// bit-reproducible restarts).
#include <omp.h>

#include <cstddef>
#include <vector>

namespace armorflow::cfd::detail {

// Loops over fewer elements run serially: on a shared 2-core machine a parallel region costs more
// than it saves for small grids (and a descheduled thread stalls every barrier).
constexpr std::size_t kParallelMinimum = 40000;
inline bool parallelWorth(std::size_t n) {
  return n >= kParallelMinimum && omp_get_max_threads() > 1;
}

template <class F>
double deterministicSum(std::size_t n, F&& f) {
  if (!parallelWorth(n)) {
    double s = 0.0;
    for (std::size_t i = 0; i < n; ++i) s += f(i);
    return s;
  }
  const int nt = omp_get_max_threads();
  std::vector<double> part(static_cast<std::size_t>(nt), 0.0);
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
    const std::size_t lo = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
    const std::size_t hi = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
    double s = 0.0;
    for (std::size_t i = lo; i < hi; ++i) s += f(i);
    part[static_cast<std::size_t>(t)] = s;
  }
  double s = 0.0;
  for (double p : part) s += p;
  return s;
}

}  // namespace armorflow::cfd::detail
