#pragma once
// All walls of a scene. A wall is addressed by one index, in the order the walls were added (so
// contact history keyed by wall index stays valid when walls are added).
#include <cstddef>
#include <vector>

#include "armorflow/dem/PlaneWall.hpp"
#include "armorflow/dem/PolygonWall.hpp"

namespace armorflow::dem {

// Where a ball centre lies relative to a wall.
struct WallProximity {
  double distance;  // m, from the wall surface to the centre (signed for planes)
  Vec3 normal;      // unit, from the wall towards the centre
};

class WallSet {
 public:
  std::size_t addPlane(const Vec3& point, const Vec3& normal);  // normal need not be unit
  std::size_t addPolygon(PolygonWall polygon);

  std::size_t size() const { return order_.size(); }
  const std::vector<PlaneWall>& planes() const { return planes_; }
  const std::vector<PolygonWall>& polygons() const { return polygons_; }

  WallProximity proximity(std::size_t wall, const Vec3& x) const {
    const Entry e = order_[wall];
    if (e.isPlane) {
      const PlaneWall& p = planes_[e.index];
      return {p.signedDistance(x), p.normal};
    }
    const PolygonWall& poly = polygons_[e.index];
    const Vec3 d = x - poly.closestPoint(x);
    const double dist = d.norm();
    if (dist > 0.0) return {dist, d / dist};
    return {0.0, poly.normal()};
  }

 private:
  struct Entry {
    bool isPlane;
    std::size_t index;  // into planes_ or polygons_
  };
  std::vector<Entry> order_;
  std::vector<PlaneWall> planes_;
  std::vector<PolygonWall> polygons_;
};

}  // namespace armorflow::dem
