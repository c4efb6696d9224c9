#pragma once
// The shape of a rigid body: its balls in the body (principal-axis) frame, centred on the centre
// of mass, with mass, volume and principal moments of inertia. Built once per template and shared
// by every body placed from it (Scene::addBody).
#include <vector>

#include "armorflow/dem/MassProperties.hpp"
#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

class RigidShape {
 public:
  // A single sphere (analytic properties).
  static RigidShape sphere(double radius, double density);
  // A clump: the union of `balls` (given in any frame, the "definition frame") of uniform density
  // (kg/m³). Mass properties by octree integration (MassProperties.hpp) with leaves of
  // r_min / cellsPerRadius; the balls are re-expressed in the principal frame.
  static RigidShape clump(const std::vector<BallSpec>& balls, double density,
                          int cellsPerRadius = 128);

  const std::vector<BallSpec>& balls() const { return balls_; }  // principal frame, COM at 0
  double density() const { return density_; }                    // kg/m³
  double volume() const { return props_.volume; }                // m³, union of the balls
  double mass() const { return density_ * props_.volume; }       // kg
  const Vec3& principalInertia() const { return inertia_; }      // kg·m², I1 ≤ I2 ≤ I3
  // Volume-equivalent diameter (6V/π)^(1/3), m.
  double equivalentDiameter() const;
  // Rotation taking principal-frame vectors to the definition frame, and where the centre of
  // mass lies in the definition frame: x_def = centroid + R x_principal.
  const Quat& principalToDefinition() const { return principalToDefinition_; }
  const Vec3& centroidInDefinition() const { return props_.centroid; }
  const MassProperties& massProperties() const { return props_; }
  // Largest distance from the centre of mass to a ball surface, m.
  double outerRadius() const;
  bool isSingleSphere() const { return balls_.size() == 1; }

 private:
  std::vector<BallSpec> balls_;
  double density_ = 0.0;
  MassProperties props_;
  Vec3 inertia_{0.0, 0.0, 0.0};
  Quat principalToDefinition_ = Quat::Identity();
};

}  // namespace armorflow::dem
