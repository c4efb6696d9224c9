#pragma once
// An infinite plane wall: the half-space behind it (opposite to `normal`) is solid, balls live on
// the side the normal points to. Used for flume walls and the bed32k box.
#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

struct PlaneWall {
  Vec3 point{0.0, 0.0, 0.0};   // m, any point of the plane
  Vec3 normal{0.0, 0.0, 1.0};  // unit, pointing into the domain

  // Signed distance of x from the plane (m), positive on the domain side.
  double signedDistance(const Vec3& x) const { return normal.dot(x - point); }
};

}  // namespace armorflow::dem
