#include "armorflow/dem/BallArrays.hpp"

namespace armorflow::dem {

void BallArrays::reserve(std::size_t n) {
  position.reserve(n);
  radius.reserve(n);
  velocity.reserve(n);
  angularVelocity.reserve(n);
  mass.reserve(n);
  body.reserve(n);
  offset.reserve(n);
  arm.reserve(n);
  force.reserve(n);
  torque.reserve(n);
}

std::size_t BallArrays::append(std::uint32_t bodyIndex, const Vec3& bodyFrameOffset, double r,
                               double m) {
  position.push_back(Vec3::Zero());
  radius.push_back(r);
  velocity.push_back(Vec3::Zero());
  angularVelocity.push_back(Vec3::Zero());
  mass.push_back(m);
  body.push_back(bodyIndex);
  offset.push_back(bodyFrameOffset);
  arm.push_back(Vec3::Zero());
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  return radius.size() - 1;
}

}  // namespace armorflow::dem
