// computePorosity(): groups balls by body, lets the method deposit them (in parallel, in fixed
// chunks so the result does not depend on the thread count), scatters in ball order, smooths,
// clamps.
#include "armorflow/dem/Porosity.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/dem/PorosityGeometry.hpp"
#include "armorflow/dem/PorosityMethod.hpp"
#include "armorflow/dem/PorositySmoothing.hpp"

namespace armorflow::dem {
namespace {

constexpr double kPi = std::numbers::pi;

std::string vecText(const Eigen::Vector3d& v) {
  return fmt() << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
}

void checkSize(std::size_t actual, std::size_t expected, const char* what, const char* per) {
  if (actual != 0 && actual != expected)
    throw Error(ExitCode::Internal, fmt() << "porosity: " << what << " has " << actual
                                          << " entries, expected " << expected << " (one per "
                                          << per << ") or none");
}

// Balls grouped by body: order[offset[b] .. offset[b+1]) are the balls of body b, ascending.
struct BodyGroups {
  std::vector<std::size_t> order;
  std::vector<std::size_t> offset;
  std::size_t bodyCount() const { return offset.size() - 1; }
  std::span<const std::size_t> balls(std::size_t b) const {
    return {order.data() + offset[b], offset[b + 1] - offset[b]};
  }
};

BodyGroups groupByBody(const PorosityBalls& balls, std::size_t bodyCount) {
  const std::size_t n = balls.centre.size();
  BodyGroups g;
  g.order.resize(n);
  if (balls.body.empty()) {
    g.offset.resize(n + 1);
    for (std::size_t i = 0; i < n; ++i) g.order[i] = i;
    for (std::size_t i = 0; i <= n; ++i) g.offset[i] = i;
    return g;
  }
  g.offset.assign(bodyCount + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++g.offset[static_cast<std::size_t>(balls.body[i]) + 1];
  for (std::size_t b = 0; b < bodyCount; ++b) g.offset[b + 1] += g.offset[b];
  std::vector<std::size_t> fill(g.offset.begin(), g.offset.end() - 1);
  for (std::size_t i = 0; i < n; ++i) g.order[fill[static_cast<std::size_t>(balls.body[i])]++] = i;
  return g;
}

std::size_t validate(const PorosityBalls& balls, const PorositySettings& s) {
  const std::size_t n = balls.centre.size();
  checkSize(balls.radius.size(), n, "radius", "ball");
  if (balls.radius.size() != n)
    throw Error(ExitCode::Internal, fmt() << "porosity: radius has " << balls.radius.size()
                                          << " entries, expected " << n);
  checkSize(balls.body.size(), n, "body", "ball");
  checkSize(balls.ballVelocity.size(), n, "ballVelocity", "ball");
  checkSize(balls.ballVolume.size(), n, "ballVolume", "ball");
  std::size_t bodies = n;
  if (!balls.body.empty()) {
    int maxBody = -1;
    for (std::size_t i = 0; i < n; ++i) {
      if (balls.body[i] < 0)
        throw Error(ExitCode::Internal, fmt() << "porosity: ball " << i << " has body index "
                                              << balls.body[i] << ", expected >= 0");
      maxBody = std::max(maxBody, balls.body[i]);
    }
    bodies = static_cast<std::size_t>(maxBody + 1);
    if (!balls.bodyVelocity.empty()) bodies = std::max(bodies, balls.bodyVelocity.size());
  }
  if (balls.ballVelocity.empty() && !balls.bodyVelocity.empty()) {
    if (balls.bodyVelocity.size() != bodies)
      throw Error(ExitCode::Internal, fmt() << "porosity: bodyVelocity has "
                                            << balls.bodyVelocity.size() << " entries, expected "
                                            << bodies << " (one per body)");
    checkSize(balls.bodyAngularVelocity.size(), bodies, "bodyAngularVelocity", "body");
    if (!balls.bodyAngularVelocity.empty() && balls.bodyPosition.size() != bodies)
      throw Error(ExitCode::Internal, fmt() << "porosity: bodyPosition has "
                                            << balls.bodyPosition.size() << " entries, expected "
                                            << bodies << " (needed with bodyAngularVelocity)");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!balls.centre[i].allFinite())
      throw numericalError(fmt() << "porosity: ball " << i << " has a non-finite centre "
                                 << vecText(balls.centre[i]) << " m");
    if (!std::isfinite(balls.radius[i]))
      throw numericalError(fmt() << "porosity: ball " << i << " has a non-finite radius "
                                 << balls.radius[i] << " m");
  }
  if (!(s.minPorosity > 0.0 && s.minPorosity < 1.0))
    throw configError(fmt() << "porosity: min porosity " << s.minPorosity
                            << " is out of range, expected 0 < value < 1");
  if (!(s.smoothingLength >= 0.0) || !std::isfinite(s.smoothingLength))
    throw configError(fmt() << "porosity: smoothing length " << s.smoothingLength
                            << " m is invalid, expected a finite value >= 0 m");
  if (!(s.samplesPerRadius >= 1.0 && s.samplesPerRadius <= 1000.0))
    throw configError(fmt() << "porosity: samples per radius " << s.samplesPerRadius
                            << " is out of range, expected [1, 1000]");
  return bodies;
}

Eigen::Vector3d ballVelocityOf(const PorosityBalls& balls, std::size_t i) {
  if (!balls.ballVelocity.empty()) return balls.ballVelocity[i];
  if (balls.bodyVelocity.empty()) return Eigen::Vector3d::Zero();
  const std::size_t b = balls.body.empty() ? i : static_cast<std::size_t>(balls.body[i]);
  Eigen::Vector3d v = balls.bodyVelocity[b];
  if (!balls.bodyAngularVelocity.empty())
    v += balls.bodyAngularVelocity[b].cross(balls.centre[i] - balls.bodyPosition[b]);
  return v;
}

// Length of [a, e] covered by the union of `pieces` (clipped to [a, e]); pieces get sorted.
double coveredLength(std::vector<std::pair<double, double>>& pieces) {
  if (pieces.empty()) return 0.0;
  std::sort(pieces.begin(), pieces.end());
  double total = 0.0, p = pieces[0].first, q = pieces[0].second;
  for (std::size_t s = 1; s < pieces.size(); ++s) {
    if (pieces[s].first <= q) {
      q = std::max(q, pieces[s].second);
    } else {
      total += q - p;
      p = pieces[s].first;
      q = pieces[s].second;
    }
  }
  return total + (q - p);
}

}  // namespace

const Logger& porosityLogger() {
  static const Logger log("dem.porosity");
  return log;
}

std::vector<double> ownedBallVolumes(const PorosityBalls& balls, double samplesPerRadius) {
  PorositySettings s;
  s.samplesPerRadius = samplesPerRadius;
  const std::size_t bodies = validate(balls, s);
  const BodyGroups groups = groupByBody(balls, bodies);
  std::vector<double> owned(balls.centre.size(), 0.0);
  const long nBodies = static_cast<long>(groups.bodyCount());
#pragma omp parallel for schedule(dynamic, 16)
  for (long body = 0; body < nBodies; ++body) {
    const auto list = groups.balls(static_cast<std::size_t>(body));
    std::vector<std::size_t> earlier;
    std::vector<std::pair<double, double>> pieces;
    for (std::size_t n = 0; n < list.size(); ++n) {
      const std::size_t b = list[n];
      const double r = balls.radius[b];
      if (r <= 0.0) continue;
      const Eigen::Vector3d& c = balls.centre[b];
      earlier.clear();
      for (std::size_t m = 0; m < n; ++m) {
        const std::size_t o = list[m];
        if (balls.radius[o] > 0.0 && (balls.centre[o] - c).norm() < r + balls.radius[o])
          earlier.push_back(o);
      }
      double shared = 0.0;
      if (!earlier.empty()) {
        // Midpoint rule on a (2q)² lattice of lines parallel to x across the ball.
        // Only the lines through the bounding box of the shared parts are visited.
        const int q = static_cast<int>(std::ceil(samplesPerRadius));
        const double h = r / q;
        double ylo = c.y() + r, yhi = c.y() - r, zlo = c.z() + r, zhi = c.z() - r;
        for (std::size_t o : earlier) {
          const double ro = balls.radius[o];
          ylo = std::min(ylo, std::max(c.y() - r, balls.centre[o].y() - ro));
          yhi = std::max(yhi, std::min(c.y() + r, balls.centre[o].y() + ro));
          zlo = std::min(zlo, std::max(c.z() - r, balls.centre[o].z() - ro));
          zhi = std::max(zhi, std::min(c.z() + r, balls.centre[o].z() + ro));
        }
        const int jy0 = std::max(0, static_cast<int>(std::floor((ylo - (c.y() - r)) / h)));
        const int jy1 = std::min(2 * q - 1, static_cast<int>(std::floor((yhi - (c.y() - r)) / h)));
        const int kz0 = std::max(0, static_cast<int>(std::floor((zlo - (c.z() - r)) / h)));
        const int kz1 = std::min(2 * q - 1, static_cast<int>(std::floor((zhi - (c.z() - r)) / h)));
        for (int kz = kz0; kz <= kz1; ++kz) {
          const double z = c.z() - r + (kz + 0.5) * h;
          for (int jy = jy0; jy <= jy1; ++jy) {
            const double y = c.y() - r + (jy + 0.5) * h;
            const double d2 = (y - c.y()) * (y - c.y()) + (z - c.z()) * (z - c.z());
            if (d2 >= r * r) continue;
            const double half = std::sqrt(r * r - d2);
            const double a = c.x() - half, e = c.x() + half;
            pieces.clear();
            chordOverlapPieces(y, z, a, e, earlier, balls.centre, balls.radius, pieces);
            shared += coveredLength(pieces);
          }
        }
        shared *= h * h;
      }
      owned[b] = std::max(0.0, 4.0 / 3.0 * kPi * r * r * r - shared);
    }
  }
  return owned;
}

PorosityResult computePorosity(const GridSpec& grid, const PorosityBalls& balls,
                               const PorositySettings& settings) {
  return computePorosity(grid, balls, settings, porosityLogger());
}

PorosityResult computePorosity(const GridSpec& grid, const PorosityBalls& balls,
                               const PorositySettings& settings, const Logger& log) {
  const std::unique_ptr<PorosityMethod> method = makePorosityMethod(settings.method);
  const std::size_t bodies = validate(balls, settings);
  for (int d = 0; d < 3; ++d)
    if (grid.counts[static_cast<std::size_t>(d)] < 1 || !(grid.spacing[d] > 0.0))
      throw configError(fmt() << "porosity: grid has counts (" << grid.counts[0] << ", "
                              << grid.counts[1] << ", " << grid.counts[2] << ") and spacing "
                              << vecText(grid.spacing)
                              << " m, expected counts >= 1 and spacing > 0");
  const BodyGroups groups = groupByBody(balls, bodies);

  std::vector<double> owned;
  std::span<const double> ownedView = balls.ballVolume;
  if (method->needsOwnedVolume() && ownedView.empty()) {
    owned = ownedBallVolumes(balls, settings.samplesPerRadius);
    ownedView = owned;
  }
  const PorosityDepositContext ctx{grid, balls, ownedView, settings};

  // Fixed chunks of bodies (independent of the thread count), each with its own output.
  const std::size_t nBodies = groups.bodyCount();
  const std::size_t nChunks = std::min<std::size_t>(nBodies, 256);
  std::vector<std::vector<BallCellVolume>> chunkOut(nChunks);
  std::vector<double> chunkOutside(nChunks, 0.0);
#pragma omp parallel for schedule(dynamic, 1)
  for (long c = 0; c < static_cast<long>(nChunks); ++c) {
    const std::size_t uc = static_cast<std::size_t>(c);
    const std::size_t b0 = uc * nBodies / nChunks, b1 = (uc + 1) * nBodies / nChunks;
    auto& out = chunkOut[uc];
    out.reserve((groups.offset[b1] - groups.offset[b0]) * 2);
    double outside = 0.0;
    for (std::size_t b = b0; b < b1; ++b) outside += method->deposit(ctx, groups.balls(b), out);
    chunkOutside[uc] = outside;
  }

  const std::size_t nCells = grid.cellCount();
  PorosityResult res;
  res.solidVolume.assign(nCells, 0.0);
  std::vector<Eigen::Vector3d> momentum(nCells, Eigen::Vector3d::Zero());
  const bool moving = !balls.ballVelocity.empty() || !balls.bodyVelocity.empty();
  for (std::size_t c = 0; c < nChunks; ++c) {
    res.volumeOutsideGrid += chunkOutside[c];
    std::size_t lastBall = static_cast<std::size_t>(-1);
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    for (const BallCellVolume& e : chunkOut[c]) {
      res.solidVolume[e.cell] += e.volume;
      if (!moving) continue;
      if (e.ball != lastBall) {
        v = ballVelocityOf(balls, e.ball);
        lastBall = e.ball;
      }
      momentum[e.cell] += e.volume * v;
    }
  }
  for (double v : res.solidVolume) res.totalSolidVolume += v;

  if (settings.smoothingLength > 0.0) {
    smoothConservative(grid, settings.smoothingLength, res.solidVolume);
    if (moving) smoothConservative(grid, settings.smoothingLength, momentum);
  }

  const double cellVolume = grid.cellVolume();
  res.porosity.resize(nCells);
  res.solidVelocity.assign(nCells, Eigen::Vector3d::Zero());
  std::size_t lowest = 0;
  for (std::size_t i = 0; i < nCells; ++i) {
    const double vs = res.solidVolume[i];
    const double eps = 1.0 - vs / cellVolume;
    if (eps < res.minPorosityUnclamped) {
      res.minPorosityUnclamped = eps;
      lowest = i;
    }
    if (eps < settings.minPorosity) ++res.clampedCells;
    res.porosity[i] = std::clamp(eps, settings.minPorosity, 1.0);
    if (moving && vs > 1e-12 * cellVolume) res.solidVelocity[i] = momentum[i] / vs;
  }
  if (res.clampedCells > 0) {
    const std::size_t nx = static_cast<std::size_t>(grid.counts[0]);
    const std::size_t ny = static_cast<std::size_t>(grid.counts[1]);
    log.warning((fmt() << res.clampedCells << " of " << nCells
                       << " cells have a porosity below the minimum " << settings.minPorosity
                       << " and were clamped to it; lowest " << res.minPorosityUnclamped
                       << " in cell (" << lowest % nx << ", " << (lowest / nx) % ny << ", "
                       << lowest / (nx * ny) << ")"
                       << "")
                    .str());
  }
  return res;
}

}  // namespace armorflow::dem
