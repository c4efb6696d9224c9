#pragma once
// The fluid force on one particle, by part (N), and the fluid torque (N·m).
#include <cstdint>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fluid {

struct ParticleForce {
  std::uint64_t id = 0;
  Vec3 total = Vec3::Zero();  // sum of all parts below
  Vec3 drag = Vec3::Zero();   // mean-flow drag, incl. correction factor and wall correction
  Vec3 pressureGradient = Vec3::Zero();  // −V ∇p_d
  Vec3 buoyancy = Vec3::Zero();          // −ρ V g
  Vec3 lift = Vec3::Zero();              // Saffman–Mei
  Vec3 bedLift = Vec3::Zero();           // Wiberg–Smith, high-Re shear lift near a bed
  Vec3 addedMass = Vec3::Zero();
  Vec3 history = Vec3::Zero();
  Vec3 turbulent = Vec3::Zero();  // drag(u + u' − v) − drag(u − v)
  Vec3 torque = Vec3::Zero();
  // β_p (kg/s) with drag = β_p (u − v): for a semi-implicit drag in the CFD momentum equation.
  double dragCoefficient = 0.0;
  bool outsideGrid = false;  // true: the particle was outside the grid, all parts are zero
};

// The part of the fluid force whose reaction goes into the fluid momentum equation: everything
// except buoyancy and the pressure-gradient force, which the fluid equations already contain
// through −ε ∇p_d (Zhou et al. 2010, model A; CFDEMcoupling modelType A). See docs/forces.md.
inline Vec3 exchangedForce(const ParticleForce& f) {
  return f.drag + f.lift + f.bedLift + f.addedMass + f.history + f.turbulent;
}

}  // namespace armorflow::fluid
