#include "armorflow/dem/ClumpTemplates.hpp"

#include <algorithm>
#include <cmath>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/dem/RevetmentRandom.hpp"
#include "armorflow/dem/RigidShape.hpp"

namespace armorflow::dem {
namespace {

struct HalfSpace {
  Vec3 n;    // unit outward normal
  double d;  // n · x ≤ d inside
};

std::vector<HalfSpace> makePolyhedron(const Vec3& semi, RevetmentRandom& rng) {
  std::vector<HalfSpace> planes;
  for (int d = 0; d < 3; ++d)
    for (int s : {-1, 1}) {
      Vec3 n = Vec3::Zero();
      n[d] = s;
      planes.push_back({n, semi[d] * (1.0 - rng.uniform(0.0, 0.05))});
    }
  for (int k = 0; k < 30; ++k) {
    const Vec3 u = rng.direction();
    const double t = 1.0 / std::sqrt((u.array() / semi.array()).square().sum());
    const Vec3 p = t * u;  // on the ellipsoid
    const Vec3 n = (p.array() / semi.array().square()).matrix().normalized();
    planes.push_back({n, n.dot(p) * (1.0 - rng.uniform(0.0, 0.12))});
  }
  return planes;
}

double inscribedRadius(const std::vector<HalfSpace>& planes, const Vec3& x) {
  double r = 1e300;
  for (const auto& h : planes) r = std::min(r, h.d - h.n.dot(x));
  return r;
}

}  // namespace

Vec3 ballUnionExtents(const std::vector<BallSpec>& balls) {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const auto& b : balls) {
    lo = lo.cwiseMin(b.centre - Vec3::Constant(b.radius));
    hi = hi.cwiseMax(b.centre + Vec3::Constant(b.radius));
  }
  Vec3 e = hi - lo;
  std::sort(e.data(), e.data() + 3, std::greater<double>());
  return e;
}

ClumpTemplate makeClumpTemplate(StoneShape shape, int ballCount, std::uint64_t seed) {
  if (ballCount < 1 || ballCount > 100)
    throw configError(fmt() << "clump template: " << ballCount
                            << " balls per clump is out of range, expected 1 … 100");
  const StoneShapeInfo& info = stoneShapeInfo(shape);
  RevetmentRandom rng(seed);
  // Small per-template variation of the axis ratios (± 5 %), staying inside the category.
  const Vec3 semi(1.0, info.intermediateOverLong * rng.uniform(0.95, 1.05),
                  info.shortOverLong * rng.uniform(0.95, 1.05));
  const std::vector<HalfSpace> planes = makePolyhedron(semi, rng);

  // Lattice of interior points with their inscribed radii.
  const int nLong = 16;
  const double h = 2.0 / nLong;
  std::vector<Vec3> pts;
  std::vector<double> rad;
  const int ny = static_cast<int>(std::ceil(2.0 * semi.y() / h)),
            nz = static_cast<int>(std::ceil(2.0 * semi.z() / h));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nLong; ++i) {
        const Vec3 x(-1.0 + (i + 0.5) * h, -semi.y() + (j + 0.5) * 2.0 * semi.y() / ny,
                     -semi.z() + (k + 0.5) * 2.0 * semi.z() / nz);
        const double r = inscribedRadius(planes, x);
        if (r > 0.0) {
          pts.push_back(x);
          rad.push_back(r);
        }
      }
  if (pts.empty()) throw Error(ExitCode::Internal, "clump template: empty polyhedron");
  const double rMax = *std::max_element(rad.begin(), rad.end());
  std::vector<char> covered(pts.size(), 0);
  std::vector<BallSpec> balls;
  for (int b = 0; b < ballCount; ++b) {
    std::size_t best = pts.size();
    long bestGain = -1;
    double bestR = 0.0;
    for (std::size_t c = 0; c < pts.size(); ++c) {
      if (rad[c] < 0.3 * rMax) continue;
      const double r2 = rad[c] * rad[c];
      long gain = 0;
      for (std::size_t s = 0; s < pts.size(); ++s)
        if (!covered[s] && (pts[s] - pts[c]).squaredNorm() <= r2) ++gain;
      // Ties (e.g. all covered): prefer the larger ball, then the lower index.
      if (gain > bestGain || (gain == bestGain && rad[c] > bestR)) {
        best = c;
        bestGain = gain;
        bestR = rad[c];
      }
    }
    if (best == pts.size() || bestGain == 0) break;  // nothing left to cover
    balls.push_back({pts[best], rad[best]});
    for (std::size_t s = 0; s < pts.size(); ++s)
      if ((pts[s] - pts[best]).squaredNorm() <= rad[best] * rad[best]) covered[s] = 1;
  }

  // Principal frame and unit volume.
  const RigidShape unit = RigidShape::clump(balls, 1.0, 24);
  const double scale = 1.0 / std::cbrt(unit.volume());
  ClumpTemplate t;
  t.shape = shape;
  for (const auto& b : unit.balls()) t.balls.push_back({b.centre * scale, b.radius * scale});
  // Principal axes come with ascending moments: the long axis has the smallest moment, so it is
  // already x; the extents are reported sorted.
  t.extents = ballUnionExtents(t.balls);
  for (const auto& b : t.balls) t.outerRadius = std::max(t.outerRadius, b.centre.norm() + b.radius);
  return t;
}

std::vector<ClumpTemplate> makeClumpTemplateSet(int ballCount, int perShape, std::uint64_t seed) {
  RevetmentRandom rng(seed);
  std::vector<ClumpTemplate> set;
  for (const auto& info : stoneShapes())
    for (int i = 0; i < perShape; ++i)
      set.push_back(makeClumpTemplate(info.shape, ballCount, rng.split()));
  return set;
}

}  // namespace armorflow::dem
