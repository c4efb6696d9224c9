#include "armorflow/dem/WallSet.hpp"

#include <cmath>

#include "armorflow/common/Error.hpp"

namespace armorflow::dem {

std::size_t WallSet::addPlane(const Vec3& point, const Vec3& normal) {
  const double len = normal.norm();
  if (!(len > 0.0) || !std::isfinite(len) || !point.allFinite())
    throw configError(
        "plane wall: the normal must be a non-zero finite vector and the point finite");
  planes_.push_back(PlaneWall{point, normal / len});
  order_.push_back({true, planes_.size() - 1});
  return order_.size() - 1;
}

std::size_t WallSet::addPolygon(PolygonWall polygon) {
  polygons_.push_back(std::move(polygon));
  order_.push_back({false, polygons_.size() - 1});
  return order_.size() - 1;
}

}  // namespace armorflow::dem
