#pragma once
// Derivatives of cell-centred fields on the structured grid: second-order central differences in
// the interior, first-order one-sided differences at the boundary cells, zero in a direction with
// a single cell. Used when the flow field does not carry the derived quantity itself.
#include <vector>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fluid {

// ∇φ per cell (unit of φ per metre).
std::vector<Vec3> cellGradient(const GridSpec& grid, const std::vector<double>& phi);
// ∇u per cell, J_ij = ∂u_i/∂x_j (1/s).
std::vector<Eigen::Matrix3d> cellVelocityGradient(const GridSpec& grid, const std::vector<Vec3>& u);
// ∇ × u per cell (1/s).
std::vector<Vec3> cellVorticity(const GridSpec& grid, const std::vector<Vec3>& u);
// ∇ × u from a velocity gradient J (J_ij = ∂u_i/∂x_j): the same as cellVorticity on the field J
// was differenced from, without differencing it again.
Vec3 curlOf(const Eigen::Matrix3d& J);
std::vector<Vec3> cellVorticity(const std::vector<Eigen::Matrix3d>& gradient);
// Du/Dt = ∂u/∂t + (u·∇)u per cell (m/s²); ∂u/∂t = (u − uOld)/dtOld, or 0 if uOld is empty or
// dtOld ≤ 0.
std::vector<Vec3> cellMaterialAcceleration(const GridSpec& grid, const std::vector<Vec3>& u,
                                           const std::vector<Vec3>& uOld, double dtOld);

}  // namespace armorflow::fluid
