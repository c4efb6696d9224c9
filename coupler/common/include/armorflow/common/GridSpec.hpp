#pragma once
// The CFD grid as both solvers see it: a structured Cartesian block of cells.
// Cell (i, j, k) spans [origin + (i, j, k) * spacing, origin + (i+1, j+1, k+1) * spacing];
// the linear index is i + nx * (j + ny * k) (x fastest). Lengths in metres.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>

namespace armorflow {

using Vec3 = Eigen::Vector3d;

struct GridSpec {
  Vec3 origin{0.0, 0.0, 0.0};           // m, lower corner of cell (0,0,0)
  Vec3 spacing{1.0, 1.0, 1.0};          // m, cell size in x, y, z
  std::array<int, 3> counts{1, 1, 1};   // cells in x, y, z

  std::size_t cellCount() const {
    return static_cast<std::size_t>(counts[0]) * static_cast<std::size_t>(counts[1]) *
           static_cast<std::size_t>(counts[2]);
  }
  double cellVolume() const { return spacing.x() * spacing.y() * spacing.z(); }
  Vec3 upper() const {
    return origin + Vec3(spacing.x() * counts[0], spacing.y() * counts[1], spacing.z() * counts[2]);
  }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(counts[0]) *
               (static_cast<std::size_t>(j) + static_cast<std::size_t>(counts[1]) *
                                                  static_cast<std::size_t>(k));
  }
  Vec3 cellCentre(int i, int j, int k) const {
    return origin + Vec3((i + 0.5) * spacing.x(), (j + 0.5) * spacing.y(), (k + 0.5) * spacing.z());
  }
  // The cell containing point p, or nothing if p is outside the grid.
  std::optional<std::array<int, 3>> cellOf(const Vec3& p) const {
    std::array<int, 3> c{};
    for (int d = 0; d < 3; ++d) {
      const double s = (p[d] - origin[d]) / spacing[d];
      if (s < 0.0 || s >= counts[d]) return std::nullopt;
      c[static_cast<std::size_t>(d)] = static_cast<int>(s);
    }
    return c;
  }
};

}  // namespace armorflow
