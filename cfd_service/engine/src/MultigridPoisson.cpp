#include "armorflow/cfd/MultigridPoisson.hpp"

#include <algorithm>

#include "Parallel.hpp"

namespace armorflow::cfd {
namespace {

template <bool ThreeD>
void sweepColour(const PoissonSystem& A, const double* b, double* x, int colour) {
  const long sy = A.s[1], sz = A.s[2];
  const double* diag = A.diag.data();
  const double* cx = A.cx.data();
  const double* cy = A.cy.data();
  const double* cz = A.cz.data();
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(A.size))
  for (int k = 0; k < A.n[2]; ++k)
    for (int j = 0; j < A.n[1]; ++j) {
      const long base = A.idx(0, j, k);
      for (int i = (j + k + colour) & 1; i < A.n[0]; i += 2) {
        const long p = base + i;
        const double d = diag[p];
        if (d <= 0.0) continue;
        double s = b[p] + cx[p] * x[p + 1] + cx[p - 1] * x[p - 1] + cy[p] * x[p + sy] +
                   cy[p - sy] * x[p - sy];
        if constexpr (ThreeD) s += cz[p] * x[p + sz] + cz[p - sz] * x[p - sz];
        x[p] = s / d;
      }
    }
}

void coarsen(const PoissonSystem& f, PoissonSystem& c, std::array<int, 3>& shift) {
  std::array<int, 3> nc{};
  for (int d = 0; d < 3; ++d) {
    shift[static_cast<std::size_t>(d)] = f.n[static_cast<std::size_t>(d)] > 1 ? 1 : 0;
    nc[static_cast<std::size_t>(d)] =
        (f.n[static_cast<std::size_t>(d)] + shift[static_cast<std::size_t>(d)]) >>
        shift[static_cast<std::size_t>(d)];
  }
  c.resize(nc);
  c.singular = f.singular;
  const long sy = f.s[1], sz = f.s[2];
  for (int k = 0; k < f.n[2]; ++k)
    for (int j = 0; j < f.n[1]; ++j)
      for (int i = 0; i < f.n[0]; ++i) {
        const long p = f.idx(i, j, k);
        if (f.diag[p] <= 0.0) continue;
        const int I = i >> shift[0], J = j >> shift[1], K = k >> shift[2];
        const long q = c.idx(I, J, K);
        c.diag[q] += f.diag[p];
        // +x coupling
        if (f.cx[p] != 0.0) {
          if (((i + 1) >> shift[0]) == I)
            c.diag[q] -= 2.0 * f.cx[p];
          else
            c.cx[q] += f.cx[p];
        }
        if (f.cy[p] != 0.0) {
          if (((j + 1) >> shift[1]) == J)
            c.diag[q] -= 2.0 * f.cy[p];
          else
            c.cy[q] += f.cy[p];
        }
        if (f.n[2] > 1 && f.cz[p] != 0.0) {
          if (((k + 1) >> shift[2]) == K)
            c.diag[q] -= 2.0 * f.cz[p];
          else
            c.cz[q] += f.cz[p];
        }
        (void)sy;
        (void)sz;
      }
  // Aggregates whose diagonal vanished (fully isolated) are made inactive.
  for (std::size_t q = 0; q < c.size; ++q)
    if (c.diag[q] < 1e-300) c.diag[q] = 0.0;
}

}  // namespace

void redBlackSweep(const PoissonSystem& A, const std::vector<double>& b, std::vector<double>& x,
                   bool reverse) {
  const int c0 = reverse ? 1 : 0;
  if (A.is3D()) {
    sweepColour<true>(A, b.data(), x.data(), c0);
    sweepColour<true>(A, b.data(), x.data(), 1 - c0);
  } else {
    sweepColour<false>(A, b.data(), x.data(), c0);
    sweepColour<false>(A, b.data(), x.data(), 1 - c0);
  }
}

void MultigridPoisson::setup(const PoissonSystem& fine) {
  // Reuse allocations when the structure is unchanged (every SIMPLE iteration).
  if (levels_.empty() || levels_[0].A.n != fine.n) {
    levels_.clear();
    levels_.push_back(Level{fine, {}, {}});
  } else {
    levels_[0].A.diag = fine.diag;
    levels_[0].A.cx = fine.cx;
    levels_[0].A.cy = fine.cy;
    levels_[0].A.cz = fine.cz;
    levels_[0].A.singular = fine.singular;
  }
  std::size_t l = 0;
  while (true) {
    const auto& A = levels_[l].A;
    const long cells = static_cast<long>(A.n[0]) * A.n[1] * A.n[2];
    if (cells <= opt_.coarsestCells || (A.n[0] <= 2 && A.n[1] <= 2 && A.n[2] <= 2)) break;
    if (levels_.size() <= l + 1) levels_.push_back(Level{});
    std::array<int, 3> shift{};
    coarsen(levels_[l].A, levels_[l + 1].A, shift);
    ++l;
  }
  levels_.resize(l + 1);
  for (auto& lv : levels_) {
    lv.x.assign(lv.A.size, 0.0);
    lv.r.assign(lv.A.size, 0.0);
  }
}

void MultigridPoisson::vcycle(const std::vector<double>& b, std::vector<double>& x) {
  levels_[0].A.b = b;
  levels_[0].x = x;
  cycle(0);
  x = levels_[0].x;
}

void MultigridPoisson::cycle(std::size_t l) {
  Level& L = levels_[l];
  if (l + 1 == levels_.size()) {
    for (int s = 0; s < opt_.coarsestSweeps; ++s) {
      redBlackSweep(L.A, L.A.b, L.x, false);
      redBlackSweep(L.A, L.A.b, L.x, true);
    }
    return;
  }
  for (int s = 0; s < opt_.preSweeps; ++s) redBlackSweep(L.A, L.A.b, L.x, false);
  L.A.residual(L.x, L.r);
  Level& C = levels_[l + 1];
  std::fill(C.A.b.begin(), C.A.b.end(), 0.0);
  std::fill(C.x.begin(), C.x.end(), 0.0);
  const int sx = L.A.n[0] > 1 ? 1 : 0, sy = L.A.n[1] > 1 ? 1 : 0, sz = L.A.n[2] > 1 ? 1 : 0;
  for (int k = 0; k < L.A.n[2]; ++k)
    for (int j = 0; j < L.A.n[1]; ++j) {
      const long base = L.A.idx(0, j, k);
      const long cb = C.A.idx(0, j >> sy, k >> sz);
      for (int i = 0; i < L.A.n[0]; ++i) C.A.b[cb + (i >> sx)] += L.r[base + i];
    }
  for (int g = 0; g < (l + 2 < levels_.size() ? opt_.gamma : 1); ++g) cycle(l + 1);
  const double w = opt_.correctionScale;
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(L.A.size))
  for (int k = 0; k < L.A.n[2]; ++k)
    for (int j = 0; j < L.A.n[1]; ++j) {
      const long base = L.A.idx(0, j, k);
      const long cb = C.A.idx(0, j >> sy, k >> sz);
      for (int i = 0; i < L.A.n[0]; ++i)
        if (L.A.diag[base + i] > 0.0) L.x[base + i] += w * C.x[cb + (i >> sx)];
    }
  for (int s = 0; s < opt_.postSweeps; ++s) redBlackSweep(L.A, L.A.b, L.x, true);
}

}  // namespace armorflow::cfd
