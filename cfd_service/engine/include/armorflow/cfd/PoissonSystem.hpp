#pragma once
// A symmetric 7-point (5-point in 2D) system on a structured block of cells, as produced by the
// pressure-correction step: diag_c x_c - sum_nb c_nb x_nb = b_c. Couplings c >= 0 are stored
// once per cell towards its +x, +y, +z neighbour. Storage has one ghost layer in each active
// direction (counts > 1), so neighbour access needs no bounds checks; ghost couplings are zero.
// Cells with diag == 0 are inactive (solid) and keep x = 0.
#include <array>
#include <cstddef>
#include <vector>

namespace armorflow::cfd {

struct PoissonSystem {
  std::array<int, 3> n{1, 1, 1};   // cells per direction
  std::array<int, 3> g{0, 0, 0};   // ghost layers (1 in active directions)
  std::array<long, 3> s{1, 0, 0};  // strides
  std::size_t size = 0;            // padded size
  bool singular = true;            // no Dirichlet row: solution defined up to a constant
  std::vector<double> diag, cx, cy, cz, b;

  void resize(const std::array<int, 3>& counts);
  long idx(int i, int j, int k) const { return (i + g[0]) + s[1] * (j + g[1]) + s[2] * (k + g[2]); }
  bool is3D() const { return n[2] > 1; }
  // r = b - A x over active cells; returns ||r||_2.
  double residual(const std::vector<double>& x, std::vector<double>& r) const;
};

}  // namespace armorflow::cfd
