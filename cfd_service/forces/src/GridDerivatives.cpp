#include "armorflow/fluid/GridDerivatives.hpp"

#include <array>

namespace armorflow::fluid {
namespace {

// ∂f/∂x_d at cell (i, j, k) for any f with operator-(f, f) and scalar division.
template <class T>
T partial(const GridSpec& g, const std::vector<T>& f, const std::array<int, 3>& c, int d,
          const T& zero) {
  const auto du = static_cast<std::size_t>(d);
  const int n = g.counts[du];
  if (n < 2) return zero;
  std::array<int, 3> lo = c, hi = c;
  lo[du] = c[du] > 0 ? c[du] - 1 : c[du];
  hi[du] = c[du] < n - 1 ? c[du] + 1 : c[du];
  const double h = (hi[du] - lo[du]) * g.spacing[d];
  return (f[g.index(hi[0], hi[1], hi[2])] - f[g.index(lo[0], lo[1], lo[2])]) / h;
}

template <class Fn>
void forEachCell(const GridSpec& g, Fn&& fn) {
  for (int k = 0; k < g.counts[2]; ++k)
    for (int j = 0; j < g.counts[1]; ++j)
      for (int i = 0; i < g.counts[0]; ++i) fn(std::array<int, 3>{i, j, k}, g.index(i, j, k));
}

}  // namespace

std::vector<Vec3> cellGradient(const GridSpec& grid, const std::vector<double>& phi) {
  std::vector<Vec3> out(grid.cellCount());
  forEachCell(grid, [&](const std::array<int, 3>& c, std::size_t n) {
    for (int d = 0; d < 3; ++d) out[n][d] = partial(grid, phi, c, d, 0.0);
  });
  return out;
}

std::vector<Eigen::Matrix3d> cellVelocityGradient(const GridSpec& grid,
                                                  const std::vector<Vec3>& u) {
  std::vector<Eigen::Matrix3d> out(grid.cellCount());
  const Vec3 zero = Vec3::Zero();
  forEachCell(grid, [&](const std::array<int, 3>& c, std::size_t n) {
    for (int d = 0; d < 3; ++d) out[n].col(d) = partial(grid, u, c, d, zero);
  });
  return out;
}

std::vector<Vec3> cellVorticity(const GridSpec& grid, const std::vector<Vec3>& u) {
  std::vector<Vec3> out(grid.cellCount());
  const Vec3 zero = Vec3::Zero();
  forEachCell(grid, [&](const std::array<int, 3>& c, std::size_t n) {
    const Vec3 dx = partial(grid, u, c, 0, zero), dy = partial(grid, u, c, 1, zero),
               dz = partial(grid, u, c, 2, zero);
    out[n] = Vec3(dy.z() - dz.y(), dz.x() - dx.z(), dx.y() - dy.x());
  });
  return out;
}

Vec3 curlOf(const Eigen::Matrix3d& J) {
  return Vec3(J(2, 1) - J(1, 2), J(0, 2) - J(2, 0), J(1, 0) - J(0, 1));
}

std::vector<Vec3> cellVorticity(const std::vector<Eigen::Matrix3d>& gradient) {
  std::vector<Vec3> out(gradient.size());
  for (std::size_t n = 0; n < gradient.size(); ++n) out[n] = curlOf(gradient[n]);
  return out;
}

std::vector<Vec3> cellMaterialAcceleration(const GridSpec& grid, const std::vector<Vec3>& u,
                                           const std::vector<Vec3>& uOld, double dtOld) {
  std::vector<Vec3> out(grid.cellCount());
  const Vec3 zero = Vec3::Zero();
  const bool unsteady = uOld.size() == u.size() && dtOld > 0.0;
  forEachCell(grid, [&](const std::array<int, 3>& c, std::size_t n) {
    const Vec3 conv = u[n].x() * partial(grid, u, c, 0, zero) +
                      u[n].y() * partial(grid, u, c, 1, zero) +
                      u[n].z() * partial(grid, u, c, 2, zero);
    out[n] = unsteady ? Vec3((u[n] - uOld[n]) / dtOld + conv) : conv;
  });
  return out;
}

}  // namespace armorflow::fluid
