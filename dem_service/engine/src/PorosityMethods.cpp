// The porosity methods and their registry table (see PorosityMethod.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/PorosityGeometry.hpp"
#include "armorflow/dem/PorosityMethod.hpp"

namespace armorflow::dem {
namespace {

constexpr double kPi = std::numbers::pi;

double ballVolume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

// Cell range [lo, hi] along axis d touched by [a, b], clipped to the grid; false if none.
bool cellRange(const GridSpec& g, int d, double a, double b, int& lo, int& hi) {
  const double s0 = (a - g.origin[d]) / g.spacing[d];
  const double s1 = (b - g.origin[d]) / g.spacing[d];
  const int n = g.counts[static_cast<std::size_t>(d)];
  if (s1 <= 0.0 || s0 >= n) return false;
  lo = std::max(0, static_cast<int>(std::floor(s0)));
  hi = std::min(n - 1, static_cast<int>(std::floor(s1)));
  return lo <= hi;
}

// Analytic volume of ball `b` in every cell it touches, times `scale`, appended to `out`.
// Returns the ball's volume (times scale) outside the grid.
double depositAnalytic(const GridSpec& g, std::size_t b, const Eigen::Vector3d& c, double r,
                       double scale, std::vector<BallCellVolume>& out) {
  const double whole = ballVolume(r) * scale;
  std::array<int, 3> lo{}, hi{};
  for (int d = 0; d < 3; ++d) {
    if (!cellRange(g, d, c[d] - r, c[d] + r, lo[static_cast<std::size_t>(d)],
                   hi[static_cast<std::size_t>(d)]))
      return whole;
  }
  // Fast path: the ball lies inside one cell.
  if (lo == hi) {
    const Eigen::Vector3d cellLo =
        g.origin +
        Eigen::Vector3d(lo[0] * g.spacing.x(), lo[1] * g.spacing.y(), lo[2] * g.spacing.z());
    const Eigen::Vector3d cellHi = cellLo + g.spacing;
    if (((c.array() - r) >= cellLo.array()).all() && ((c.array() + r) <= cellHi.array()).all()) {
      out.push_back({b, g.index(lo[0], lo[1], lo[2]), whole});
      return 0.0;
    }
  }
  // The orthant volume U at every node of the touched block, then cell = Σ ± U over its corners.
  const int ni = hi[0] - lo[0] + 2, nj = hi[1] - lo[1] + 2, nk = hi[2] - lo[2] + 2;
  thread_local std::vector<double> tx, ty, tz, u;
  tx.resize(static_cast<std::size_t>(ni));
  ty.resize(static_cast<std::size_t>(nj));
  tz.resize(static_cast<std::size_t>(nk));
  for (int i = 0; i < ni; ++i) tx[i] = (g.origin.x() + (lo[0] + i) * g.spacing.x() - c.x()) / r;
  for (int j = 0; j < nj; ++j) ty[j] = (g.origin.y() + (lo[1] + j) * g.spacing.y() - c.y()) / r;
  for (int k = 0; k < nk; ++k) tz[k] = (g.origin.z() + (lo[2] + k) * g.spacing.z() - c.z()) / r;
  u.resize(static_cast<std::size_t>(ni * nj * nk));
  for (int k = 0; k < nk; ++k)
    for (int j = 0; j < nj; ++j)
      for (int i = 0; i < ni; ++i)
        u[static_cast<std::size_t>(i + ni * (j + nj * k))] =
            unitBallUpperOrthantVolume(tx[i], ty[j], tz[k]);
  const auto U = [&](int i, int j, int k) {
    return u[static_cast<std::size_t>(i + ni * (j + nj * k))];
  };
  const double r3s = r * r * r * scale;
  double inside = 0.0;
  for (int k = 0; k + 1 < nk; ++k)
    for (int j = 0; j + 1 < nj; ++j)
      for (int i = 0; i + 1 < ni; ++i) {
        const double v = U(i, j, k) - U(i + 1, j, k) - U(i, j + 1, k) - U(i, j, k + 1) +
                         U(i + 1, j + 1, k) + U(i + 1, j, k + 1) + U(i, j + 1, k + 1) -
                         U(i + 1, j + 1, k + 1);
        if (v <= 0.0) continue;
        const double vol = v * r3s;
        out.push_back({b, g.index(lo[0] + i, lo[1] + j, lo[2] + k), vol});
        inside += vol;
      }
  return std::max(0.0, whole - inside);
}

class CentreMethod final : public PorosityMethod {
 public:
  std::string_view name() const override { return "centre"; }
  bool needsOwnedVolume() const override { return true; }
  double deposit(const PorosityDepositContext& ctx, std::span<const std::size_t> bodyBalls,
                 std::vector<BallCellVolume>& out) const override {
    double outside = 0.0;
    for (std::size_t b : bodyBalls) {
      const double v = ctx.ownedVolume[b];
      if (const auto cell = ctx.grid.cellOf(ctx.balls.centre[b]))
        out.push_back({b, ctx.grid.index((*cell)[0], (*cell)[1], (*cell)[2]), v});
      else
        outside += v;
    }
    return outside;
  }
};

class ExactMethod final : public PorosityMethod {
 public:
  std::string_view name() const override { return "exact"; }
  bool needsOwnedVolume() const override { return true; }
  double deposit(const PorosityDepositContext& ctx, std::span<const std::size_t> bodyBalls,
                 std::vector<BallCellVolume>& out) const override {
    double outside = 0.0;
    for (std::size_t b : bodyBalls) {
      const double r = ctx.balls.radius[b];
      if (r <= 0.0) continue;
      const double scale = ctx.ownedVolume[b] / ballVolume(r);
      outside += depositAnalytic(ctx.grid, b, ctx.balls.centre[b], r, scale, out);
    }
    return outside;
  }
};

class VolumeMethod final : public PorosityMethod {
 public:
  std::string_view name() const override { return "volume"; }
  bool needsOwnedVolume() const override { return false; }
  double deposit(const PorosityDepositContext& ctx, std::span<const std::size_t> bodyBalls,
                 std::vector<BallCellVolume>& out) const override {
    const GridSpec& g = ctx.grid;
    const PorosityBalls& balls = ctx.balls;
    double outside = 0.0;
    std::vector<std::size_t> earlier;
    std::vector<std::pair<double, double>> pieces;
    for (std::size_t n = 0; n < bodyBalls.size(); ++n) {
      const std::size_t b = bodyBalls[n];
      const double r = balls.radius[b];
      if (r <= 0.0) continue;
      const Eigen::Vector3d& c = balls.centre[b];
      const std::size_t first = out.size();
      outside += depositAnalytic(g, b, c, r, 1.0, out);
      earlier.clear();
      for (std::size_t m = 0; m < n; ++m) {
        const std::size_t o = bodyBalls[m];
        if (balls.radius[o] > 0.0 && (balls.centre[o] - c).norm() < r + balls.radius[o])
          earlier.push_back(o);
      }
      if (earlier.empty()) continue;
      // Lines parallel to x, aligned with the grid so that each lies in one (j, k) column.
      const int my = std::max(
          1, static_cast<int>(std::ceil(g.spacing.y() * ctx.settings.samplesPerRadius / r)));
      const int mz = std::max(
          1, static_cast<int>(std::ceil(g.spacing.z() * ctx.settings.samplesPerRadius / r)));
      const double hy = g.spacing.y() / my, hz = g.spacing.z() / mz;
      const long jy0 = static_cast<long>(std::floor((c.y() - r - g.origin.y()) / hy));
      const long jy1 = static_cast<long>(std::floor((c.y() + r - g.origin.y()) / hy));
      const long kz0 = static_cast<long>(std::floor((c.z() - r - g.origin.z()) / hz));
      const long kz1 = static_cast<long>(std::floor((c.z() + r - g.origin.z()) / hz));
      for (long kk = kz0; kk <= kz1; ++kk) {
        const double z = g.origin.z() + (static_cast<double>(kk) + 0.5) * hz;
        for (long jj = jy0; jj <= jy1; ++jj) {
          const double y = g.origin.y() + (static_cast<double>(jj) + 0.5) * hy;
          const double d2 = (y - c.y()) * (y - c.y()) + (z - c.z()) * (z - c.z());
          if (d2 >= r * r) continue;
          const double half = std::sqrt(r * r - d2);
          const double a = c.x() - half, e = c.x() + half;
          pieces.clear();
          chordOverlapPieces(y, z, a, e, earlier, balls.centre, balls.radius, pieces);
          if (pieces.empty()) continue;
          std::sort(pieces.begin(), pieces.end());
          const double area = hy * hz;
          const int cj = static_cast<int>(floorDiv(jj, my)),
                    ck = static_cast<int>(floorDiv(kk, mz));
          const bool inColumn = cj >= 0 && cj < g.counts[1] && ck >= 0 && ck < g.counts[2];
          double p = pieces[0].first, q = pieces[0].second;
          for (std::size_t s = 1; s <= pieces.size(); ++s) {
            if (s < pieces.size() && pieces[s].first <= q) {
              q = std::max(q, pieces[s].second);
              continue;
            }
            outside -= subtractSegment(g, b, inColumn, cj, ck, p, q, area, first, out);
            if (s < pieces.size()) {
              p = pieces[s].first;
              q = pieces[s].second;
            }
          }
        }
      }
      // Sampling error can push a tiny analytic share below zero; drop those.
      for (std::size_t s = first; s < out.size(); ++s) out[s].volume = std::max(0.0, out[s].volume);
    }
    return std::max(0.0, outside);
  }

 private:
  static long floorDiv(long a, long b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

  // Removes the shared segment [p, q] (× area) of ball b on a line in column (cj, ck) from the
  // ball's cell entries (from index `first` of out); returns the part that lies outside the grid.
  static double subtractSegment(const GridSpec& g, std::size_t b, bool inColumn, int cj, int ck,
                                double p, double q, double area, std::size_t first,
                                std::vector<BallCellVolume>& out) {
    if (!inColumn) return (q - p) * area;
    double outsideLength = 0.0;
    const double x0 = g.origin.x(), dx = g.spacing.x();
    const double xEnd = x0 + dx * g.counts[0];
    if (p < x0) outsideLength += std::min(q, x0) - p;
    if (q > xEnd) outsideLength += q - std::max(p, xEnd);
    p = std::max(p, x0);
    q = std::min(q, xEnd);
    if (q > p) {
      const int i0 = std::clamp(static_cast<int>(std::floor((p - x0) / dx)), 0, g.counts[0] - 1);
      const int i1 = std::clamp(static_cast<int>(std::floor((q - x0) / dx)), 0, g.counts[0] - 1);
      for (int i = i0; i <= i1; ++i) {
        const double lo = std::max(p, x0 + i * dx), hi = std::min(q, x0 + (i + 1) * dx);
        if (hi <= lo) continue;
        const std::size_t cell = g.index(i, cj, ck);
        const double v = (hi - lo) * area;
        bool found = false;
        for (std::size_t s = first; s < out.size(); ++s) {
          if (out[s].cell == cell) {
            out[s].volume -= v;
            found = true;
            break;
          }
        }
        if (!found) out.push_back({b, cell, -v});
      }
    }
    return outsideLength * area;
  }
};

template <class M>
std::unique_ptr<PorosityMethod> make() {
  return std::make_unique<M>();
}

// The registry: one row per method.
constexpr PorosityMethodEntry kMethods[] = {
    {"centre", &make<CentreMethod>,
     "whole ball volume to the cell holding its centre (PFC3D CCFD coarse grid)"},
    {"exact", &make<ExactMethod>,
     "analytic ball-cell intersection, clump overlaps removed by scaling each ball to its owned "
     "volume"},
    {"volume", &make<VolumeMethod>,
     "analytic ball-cell intersection minus clump overlaps located per cell by line sampling"},
};

}  // namespace

std::span<const PorosityMethodEntry> porosityMethods() { return kMethods; }

std::vector<std::string> porosityMethodNames() {
  std::vector<std::string> names;
  for (const auto& m : kMethods) names.emplace_back(m.name);
  return names;
}

std::unique_ptr<PorosityMethod> makePorosityMethod(std::string_view name) {
  for (const auto& m : kMethods)
    if (m.name == name) return m.factory();
  std::string valid;
  for (const auto& m : kMethods) {
    if (!valid.empty()) valid += ", ";
    valid += m.name;
  }
  throw configError("porosity method '" + std::string(name) +
                    "' is unknown; valid methods: " + valid);
}

}  // namespace armorflow::dem
