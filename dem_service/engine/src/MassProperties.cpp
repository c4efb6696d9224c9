#include "armorflow/dem/MassProperties.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

namespace armorflow::dem {
namespace {

// Raw moments about a reference point: ∫dV, ∫p dV, ∫p pᵀ dV.
struct Moments {
  double v = 0.0;
  Vec3 m1 = Vec3::Zero();
  Mat3 m2 = Mat3::Zero();
  void addCube(const Vec3& p, double s) {
    const double vol = 8.0 * s * s * s;
    v += vol;
    m1 += vol * p;
    m2 += vol * (p * p.transpose() + Mat3::Identity() * (s * s / 3.0));
  }
};

class OctreeIntegrator {
 public:
  OctreeIntegrator(const std::vector<BallSpec>& balls, const Vec3& origin, int maxDepth)
      : balls_(balls),
        origin_(origin),
        maxDepth_(maxDepth),
        candidates_(static_cast<std::size_t>(maxDepth) + 2) {}

  void run(double halfSize) {
    auto& root = candidates_[0];
    root.resize(balls_.size());
    for (std::size_t i = 0; i < balls_.size(); ++i) root[i] = static_cast<int>(i);
    visit(origin_, halfSize, 0, false);
  }

  Moments fine, coarse;
  double bound0 = 0.0, bound1 = 0.0, bound2 = 0.0;  // Σ V_leaf, Σ V|p|max, Σ V|p|²max
  long leaves = 0;

 private:
  // coarseDone: an ancestor at depth maxDepth−1 already gave the coarse (2h) estimate.
  void visit(const Vec3& c, double s, int depth, bool coarseDone) {
    const double halfDiag = s * std::sqrt(3.0);
    const auto& in = candidates_[static_cast<std::size_t>(depth)];
    auto& out = candidates_[static_cast<std::size_t>(depth) + 1];
    out.clear();
    double dmin = std::numeric_limits<double>::infinity();
    for (int b : in) {
      const BallSpec& ball = balls_[static_cast<std::size_t>(b)];
      const double d = (c - ball.centre).norm() - ball.radius;
      if (d <= -halfDiag) {  // the whole cell lies in this ball
        add(c, s, coarseDone);
        return;
      }
      if (d < halfDiag) out.push_back(b);
      dmin = std::min(dmin, d);
    }
    if (out.empty()) return;  // no ball reaches the cell
    const Vec3 p = c - origin_;
    if (depth == maxDepth_) {  // boundary leaf: midpoint rule
      if (dmin < 0.0) fine.addCube(p, s);
      const double vol = 8.0 * s * s * s;
      const double r = p.norm() + halfDiag;
      bound0 += vol;
      bound1 += vol * r;
      bound2 += vol * r * r;
      ++leaves;
      return;
    }
    if (depth == maxDepth_ - 1 && !coarseDone) {
      if (dmin < 0.0) coarse.addCube(p, s);
      coarseDone = true;
    }
    const double h = 0.5 * s;
    for (int k = 0; k < 8; ++k) {
      const Vec3 child = c + Vec3((k & 1) ? h : -h, (k & 2) ? h : -h, (k & 4) ? h : -h);
      visit(child, h, depth + 1, coarseDone);
      // visit() overwrote candidates_[depth + 1] for its own children only; ours are intact
      // because it writes at depth + 2 and reads at depth + 1.
    }
  }

  void add(const Vec3& c, double s, bool coarseDone) {
    const Vec3 p = c - origin_;
    fine.addCube(p, s);
    if (!coarseDone) coarse.addCube(p, s);
  }

  const std::vector<BallSpec>& balls_;
  Vec3 origin_;
  int maxDepth_;
  std::vector<std::vector<int>> candidates_;
};

Mat3 inertiaFromCentral(const Mat3& s) { return Mat3::Identity() * s.trace() - s; }

}  // namespace

MassProperties sphereMassProperties(double radius) {
  MassProperties p;
  p.volume = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  p.centroid = Vec3::Zero();
  p.inertiaPerDensity = Mat3::Identity() * (0.4 * radius * radius * p.volume);
  return p;
}

MassProperties unionMassProperties(const std::vector<BallSpec>& balls, int cellsPerRadius) {
  assert(!balls.empty() && cellsPerRadius > 0);
  if (balls.size() == 1) {
    MassProperties p = sphereMassProperties(balls[0].radius);
    p.centroid = balls[0].centre;
    return p;
  }
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  double rmin = std::numeric_limits<double>::infinity();
  for (const auto& b : balls) {
    lo = lo.cwiseMin(b.centre - Vec3::Constant(b.radius));
    hi = hi.cwiseMax(b.centre + Vec3::Constant(b.radius));
    rmin = std::min(rmin, b.radius);
  }
  const Vec3 origin = 0.5 * (lo + hi);
  const double half = 0.5 * (hi - lo).maxCoeff() * (1.0 + 1e-9);
  const double leaf = rmin / cellsPerRadius;
  const int depth = std::max(1, static_cast<int>(std::ceil(std::log2(2.0 * half / leaf))));

  OctreeIntegrator oct(balls, origin, depth);
  oct.run(half);

  MassProperties p;
  const Moments& m = oct.fine;
  p.volume = m.v;
  const Vec3 c = m.m1 / m.v;
  p.centroid = origin + c;
  p.inertiaPerDensity = inertiaFromCentral(m.m2 - m.v * c * c.transpose());
  p.volumeErrorBound = oct.bound0;
  p.volumeErrorEstimate = std::abs(oct.fine.v - oct.coarse.v);
  // First-order propagation of the leaf bounds through S = M2 − M1 M1ᵀ / V and J = tr(S) 1 − S:
  // |ΔS_ab| ≤ B2 + 2|c| B1 + |c|² B0, |ΔJ_ab| ≤ 4 max|ΔS|.
  const double cn = c.norm();
  p.inertiaErrorBound = 4.0 * (oct.bound2 + 2.0 * cn * oct.bound1 + cn * cn * oct.bound0);
  p.leafCount = oct.leaves;
  return p;
}

}  // namespace armorflow::dem
