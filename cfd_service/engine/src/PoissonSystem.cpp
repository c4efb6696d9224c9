#include "armorflow/cfd/PoissonSystem.hpp"

#include <cmath>

#include "Parallel.hpp"

namespace armorflow::cfd {

void PoissonSystem::resize(const std::array<int, 3>& counts) {
  n = counts;
  g = {1, 1, counts[2] > 1 ? 1 : 0};
  s[0] = 1;
  s[1] = n[0] + 2 * g[0];
  s[2] = s[1] * (n[1] + 2 * g[1]);
  size = static_cast<std::size_t>(s[2]) * static_cast<std::size_t>(n[2] + 2 * g[2]);
  diag.assign(size, 0.0);
  cx.assign(size, 0.0);
  cy.assign(size, 0.0);
  cz.assign(size, 0.0);
  b.assign(size, 0.0);
}

double PoissonSystem::residual(const std::vector<double>& x, std::vector<double>& r) const {
  r.resize(size);
  const long sy = s[1], sz = s[2];
  const bool three = is3D();
  double sum = 0.0;
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(size))
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j) {
      const long base = idx(0, j, k);
      for (int i = 0; i < n[0]; ++i) {
        const long p = base + i;
        if (diag[p] <= 0.0) {
          r[p] = 0.0;
          continue;
        }
        double a = b[p] - diag[p] * x[p] + cx[p] * x[p + 1] + cx[p - 1] * x[p - 1] +
                   cy[p] * x[p + sy] + cy[p - sy] * x[p - sy];
        if (three) a += cz[p] * x[p + sz] + cz[p - sz] * x[p - sz];
        r[p] = a;
      }
    }
  // Deterministic (thread-order independent) sum: reproducible restarts.
  sum = detail::deterministicSum(size, [&](std::size_t i) { return r[i] * r[i]; });
  return std::sqrt(sum);
}

}  // namespace armorflow::cfd
