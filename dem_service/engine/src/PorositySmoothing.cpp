#include "armorflow/dem/PorositySmoothing.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

namespace armorflow::dem {
namespace {

// Scatter weights w_k, k = −K..K, of a Gaussian of width sigma integrated over cells of size h.
std::vector<double> gaussianCellWeights(double sigma, double h) {
  const int K = static_cast<int>(std::ceil(3.0 * sigma / h));
  std::vector<double> w(static_cast<std::size_t>(2 * K + 1));
  const double s = 1.0 / (sigma * std::sqrt(2.0));
  for (int k = -K; k <= K; ++k)
    w[static_cast<std::size_t>(k + K)] =
        0.5 * (std::erf((k + 0.5) * h * s) - std::erf((k - 0.5) * h * s));
  double sum = 0.0;
  for (double x : w) sum += x;
  for (double& x : w) x /= sum;
  return w;
}

bool isZero(double v) { return v == 0.0; }
bool isZero(const Eigen::Vector3d& v) { return v.isZero(0.0); }
template <class T>
T zero() {
  if constexpr (std::is_same_v<T, double>)
    return 0.0;
  else
    return T::Zero();
}

template <class T>
void smoothAxis(const GridSpec& grid, int axis, double sigma, std::span<T> values) {
  const int n = grid.counts[static_cast<std::size_t>(axis)];
  const std::vector<double> w = gaussianCellWeights(sigma, grid.spacing[axis]);
  const int K = static_cast<int>(w.size() / 2);
  if (K == 0 || n == 1) return;
  // Weight that leaves the grid is mirrored back at the wall (no-flux boundary): total conserved
  // and a uniform field stays uniform. Folding handles kernels longer than the grid.
  const auto fold = [n](int t) {
    int m = t % (2 * n);
    if (m < 0) m += 2 * n;
    return m < n ? m : 2 * n - 1 - m;
  };
  const std::size_t nx = static_cast<std::size_t>(grid.counts[0]);
  const std::size_t ny = static_cast<std::size_t>(grid.counts[1]);
  const std::size_t stride = axis == 0 ? 1 : axis == 1 ? nx : nx * ny;
  const std::size_t lines = grid.cellCount() / static_cast<std::size_t>(n);
#pragma omp parallel
  {
    std::vector<T> in(static_cast<std::size_t>(n)), out(static_cast<std::size_t>(n));
#pragma omp for schedule(static)
    for (long line = 0; line < static_cast<long>(lines); ++line) {
      // Start of the line: the cell index with the axis coordinate set to 0.
      const std::size_t l = static_cast<std::size_t>(line);
      std::size_t start;
      if (axis == 0)
        start = l * nx;
      else if (axis == 1)
        start = (l % nx) + (l / nx) * nx * ny;
      else
        start = l;
      bool any = false;
      for (int i = 0; i < n; ++i) {
        in[static_cast<std::size_t>(i)] = values[start + static_cast<std::size_t>(i) * stride];
        out[static_cast<std::size_t>(i)] = zero<T>();
        if (!isZero(in[static_cast<std::size_t>(i)])) any = true;
      }
      if (!any) continue;
      for (int i = 0; i < n; ++i) {
        if (isZero(in[static_cast<std::size_t>(i)])) continue;
        const T v = in[static_cast<std::size_t>(i)];
        for (int k = -K; k <= K; ++k) {
          const int t = (i + k < 0 || i + k >= n) ? fold(i + k) : i + k;
          out[static_cast<std::size_t>(t)] += w[static_cast<std::size_t>(k + K)] * v;
        }
      }
      for (int i = 0; i < n; ++i)
        values[start + static_cast<std::size_t>(i) * stride] = out[static_cast<std::size_t>(i)];
    }
  }
}

template <class T>
void smooth(const GridSpec& grid, double sigma, std::span<T> values) {
  if (!(sigma > 0.0)) return;
  for (int axis = 0; axis < 3; ++axis) smoothAxis(grid, axis, sigma, values);
}

}  // namespace

void smoothConservative(const GridSpec& grid, double sigma, std::span<double> values) {
  smooth(grid, sigma, values);
}
void smoothConservative(const GridSpec& grid, double sigma, std::span<Eigen::Vector3d> values) {
  smooth(grid, sigma, values);
}

}  // namespace armorflow::dem
