#include "armorflow/dem/PolygonWall.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "armorflow/common/Error.hpp"

namespace armorflow::dem {
namespace {
// The point of segment [a, b] closest to x.
Vec3 closestOnSegment(const Vec3& a, const Vec3& b, const Vec3& x) {
  const Vec3 ab = b - a;
  const double t = std::clamp((x - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return a + t * ab;
}
}  // namespace

PolygonWall::PolygonWall(std::vector<Vec3> vertices) : vertices_(std::move(vertices)) {
  const std::size_t n = vertices_.size();
  if (n < 3) throw configError("polygon wall: needs at least 3 vertices, got " + std::to_string(n));
  // Newell's normal: robust for any planar polygon.
  Vec3 nn = Vec3::Zero();
  double size = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3& a = vertices_[k];
    const Vec3& b = vertices_[(k + 1) % n];
    nn += a.cross(b);
    size = std::max(size, (b - a).norm());
  }
  if (!(nn.norm() > 1e-12 * size * size))
    throw configError("polygon wall: vertices are collinear or coincident (zero area)");
  normal_ = nn.normalized();
  for (std::size_t k = 0; k < n; ++k) {
    const double off = normal_.dot(vertices_[k] - vertices_[0]);
    if (std::abs(off) > 1e-9 * size)
      throw configError("polygon wall: vertex " + std::to_string(k) + " is " + std::to_string(off) +
                        " m off the plane of the others; expected coplanar");
  }
  inward_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 e = vertices_[(k + 1) % n] - vertices_[k];
    inward_[k] = normal_.cross(e).normalized();
    for (std::size_t m = 0; m < n; ++m)
      if (inward_[k].dot(vertices_[m] - vertices_[k]) < -1e-9 * size)
        throw configError("polygon wall: not convex at edge " + std::to_string(k) +
                          "; split it into triangles or convex parts");
  }
}

Vec3 PolygonWall::closestPoint(const Vec3& x) const {
  const Vec3 q = x - normal_.dot(x - vertices_[0]) * normal_;  // projection onto the plane
  const std::size_t n = vertices_.size();
  bool inside = true;
  for (std::size_t k = 0; k < n && inside; ++k) inside = inward_[k].dot(q - vertices_[k]) >= 0.0;
  if (inside) return q;
  // Outside: for a convex polygon the closest point lies on an edge (or at a vertex).
  Vec3 best = vertices_[0];
  double bestD2 = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 c = closestOnSegment(vertices_[k], vertices_[(k + 1) % n], q);
    const double d2 = (c - q).squaredNorm();
    if (d2 < bestD2) {
      bestD2 = d2;
      best = c;
    }
  }
  return best;
}

}  // namespace armorflow::dem
