#pragma once
// A finite planar convex polygon (a triangle is the 3-vertex case), e.g. a face of a slope core.
// Two-sided: a ball touches it on its face, along an edge or at a vertex, whichever holds the
// closest point; the contact normal is from that point to the ball centre.
#include <vector>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

class PolygonWall {
 public:
  // Vertices in order around the polygon (either sense). Throws armorflow::Error(Config) if there
  // are fewer than 3, they are not coplanar (tolerance 1e-9 of the size) or not convex.
  explicit PolygonWall(std::vector<Vec3> vertices);

  // The point of the polygon closest to x.
  Vec3 closestPoint(const Vec3& x) const;
  const std::vector<Vec3>& vertices() const { return vertices_; }
  const Vec3& normal() const { return normal_; }  // unit, right-handed with the vertex order

 private:
  std::vector<Vec3> vertices_;
  std::vector<Vec3> inward_;  // unit in-plane normal of each edge, pointing into the polygon
  Vec3 normal_;
};

}  // namespace armorflow::dem
