#pragma once
// Basic geometric types of the DEM engine. Lengths in m, velocities in m/s, angles in rad.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace armorflow::dem {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
// Unit quaternion (w, x, y, z) rotating body (principal-axis) frame vectors into the world frame.
using Quat = Eigen::Quaterniond;

// One ball of a clump definition, in the clump's own frame.
struct BallSpec {
  Vec3 centre{0.0, 0.0, 0.0};  // m
  double radius = 0.0;         // m
};

}  // namespace armorflow::dem
