#include "armorflow/dem/RigidShape.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "armorflow/common/Error.hpp"

namespace armorflow::dem {
namespace {
void checkPositive(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v))
    throw configError(std::string("rigid shape: ") + what + " = " + std::to_string(v) +
                      " must be a positive finite number");
}
}  // namespace

RigidShape RigidShape::sphere(double radius, double density) {
  checkPositive(radius, "ball radius (m)");
  checkPositive(density, "density (kg/m³)");
  RigidShape s;
  s.balls_ = {BallSpec{Vec3::Zero(), radius}};
  s.density_ = density;
  s.props_ = sphereMassProperties(radius);
  s.inertia_ = Vec3::Constant(density * s.props_.inertiaPerDensity(0, 0));
  return s;
}

RigidShape RigidShape::clump(const std::vector<BallSpec>& balls, double density,
                             int cellsPerRadius) {
  if (balls.empty()) throw configError("rigid shape: a clump needs at least one ball");
  for (const auto& b : balls) checkPositive(b.radius, "ball radius (m)");
  checkPositive(density, "density (kg/m³)");
  if (balls.size() == 1) {
    RigidShape s = sphere(balls[0].radius, density);
    s.props_.centroid = balls[0].centre;
    return s;
  }
  RigidShape s;
  s.density_ = density;
  s.props_ = unionMassProperties(balls, cellsPerRadius);
  // Principal axes: eigenvectors of the inertia tensor (ascending moments), made right-handed so
  // that they form a proper rotation.
  Eigen::SelfAdjointEigenSolver<Mat3> eig(s.props_.inertiaPerDensity);
  Mat3 axes = eig.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
  s.inertia_ = density * eig.eigenvalues();
  s.principalToDefinition_ = Quat(axes).normalized();
  const Mat3 toPrincipal = axes.transpose();
  s.balls_.reserve(balls.size());
  for (const auto& b : balls)
    s.balls_.push_back(BallSpec{toPrincipal * (b.centre - s.props_.centroid), b.radius});
  return s;
}

double RigidShape::equivalentDiameter() const {
  return std::cbrt(6.0 * volume() / std::numbers::pi);
}

double RigidShape::outerRadius() const {
  double r = 0.0;
  for (const auto& b : balls_) r = std::max(r, b.centre.norm() + b.radius);
  return r;
}

}  // namespace armorflow::dem
