#pragma once
// Force laws of the contact models, as plain inline functions of plain values (the model classes
// only gather inputs and call these). Sign convention: n is the unit contact normal pointing
// towards the ball that receives the force, δ > 0 is the overlap, velocities are those of that
// ball relative to its partner at the contact point.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem::law {

// Effective (reduced) mass of a contact, kg. A wall has infinite mass: pass m2 = +inf → m1.
inline double effectiveMass(double m1, double m2) {
  return std::isinf(m2) ? m1 : m1 * m2 / (m1 + m2);
}

// Effective radius R̄ = r1 r2 / (r1 + r2), m; a wall (r2 = +inf) gives r1. Used by rolling
// resistance (PFC 6 manual, "Rolling Resistance Linear Model").
inline double effectiveRadius(double r1, double r2) {
  return std::isinf(r2) ? r1 : r1 * r2 / (r1 + r2);
}

// Dashpot coefficient of the linear model, N·s/m: c = 2 β sqrt(m_eff k), β the critical damping
// ratio (PFC 6 manual, "Linear Model", dashpot force; Cundall & Strack 1979, Géotechnique 29:47).
inline double dashpotCoefficient(double beta, double effectiveMassKg, double stiffness) {
  return 2.0 * beta * std::sqrt(effectiveMassKg * stiffness);
}

// Linear normal force, N, positive = repulsive: F_n = k_n δ + c_n δ̇ (PFC linear, dashpot mode 0:
// the full dashpot acts, so the force may become attractive shortly before separation). Returns
// the total; the linear (spring) part k_n δ is what limits friction and rolling in PFC.
inline double linearNormalForce(double overlap, double overlapRate, double kn, double cn) {
  return kn * overlap + cn * overlapRate;
}

// Rotates a tangential history vector (shear force or rolling moment) into the current contact
// plane while keeping its length: the history is carried with the contact as the normal turns
// (PFC updates the shear force "with the contact"; LIGGGHTS/LAMMPS pair gran do the same).
inline Vec3 rotateIntoPlane(const Vec3& h, const Vec3& n) {
  const double h2 = h.squaredNorm();
  if (h2 == 0.0) return h;
  const Vec3 p = h - h.dot(n) * n;
  const double p2 = p.squaredNorm();
  return p2 > 0.0 ? Vec3(p * std::sqrt(h2 / p2)) : Vec3::Zero();
}

struct ShearForce {
  Vec3 spring;   // N, the updated history (spring force, Coulomb-limited)
  Vec3 total;    // N, spring + dashpot: the force applied
  bool sliding;  // Coulomb limit reached
};

// Incremental linear shear force with Coulomb slip (PFC 6, "Linear Model"):
//   F_s* = F_s(old, rotated) − k_s v_s Δt;
//   |F_s*| ≤ μ F_n^l: F_s = F_s*, dashpot F_d = −c_s v_s added;
//   else sliding:     F_s = μ F_n^l F_s*/|F_s*|, no shear dashpot (PFC dashpot mode 0).
// v_s: tangential velocity of this ball relative to its partner at the contact point, m/s.
inline ShearForce linearShearForce(const Vec3& rotatedOld, const Vec3& vs, double dt, double ks,
                                   double cs, double mu, double normalSpringForce) {
  const Vec3 trial = rotatedOld - (ks * dt) * vs;
  const double limit = mu * std::max(0.0, normalSpringForce);
  const double t2 = trial.squaredNorm();
  if (t2 > limit * limit) {
    const Vec3 s = trial * (limit / std::sqrt(t2));
    return {s, s, true};
  }
  return {trial, trial - cs * vs, false};
}

// Linear rolling-resistance moment (PFC 6, "Rolling Resistance Linear Model", rrlinear):
//   M_r* = M_r(old, rotated) − k_r Δθ_b,  k_r = k_s R̄²,  |M_r| ≤ μ_r R̄ F_n^l.
// omegaBend: the bending part (normal component removed) of this ball's angular velocity relative
// to its partner, rad/s. Returns the moment on this ball, N·m; no dashpot (as in PFC).
inline Vec3 rollingResistanceMoment(const Vec3& rotatedOld, const Vec3& omegaBend, double dt,
                                    double kr, double maxMoment) {
  const Vec3 trial = rotatedOld - (kr * dt) * omegaBend;
  const double limit = std::max(0.0, maxMoment);
  const double t2 = trial.squaredNorm();
  if (t2 > limit * limit) return trial * (limit / std::sqrt(t2));
  return trial;
}

// Rolling stiffness of rrlinear, N·m/rad: k_r = k_s R̄².
inline double rollingStiffness(double ks, double rbar) { return ks * rbar * rbar; }

// Coefficient of restitution of the linear spring–dashpot with full dashpot (contact ends when the
// overlap returns to zero): e = exp(−β π / sqrt(1 − β²)), 0 ≤ β < 1 (e.g. Schäfer, Dippel & Wolf
// 1996, J. Phys. I France 6:5). Duration t_c = π / (ω0 sqrt(1 − β²)), ω0 = sqrt(k/m_eff).
inline double linearRestitution(double beta) {
  return std::exp(-beta * std::numbers::pi / std::sqrt(1.0 - beta * beta));
}
inline double linearContactDuration(double beta, double stiffness, double effectiveMassKg) {
  return std::numbers::pi / (std::sqrt(stiffness / effectiveMassKg) * std::sqrt(1.0 - beta * beta));
}

}  // namespace armorflow::dem::law
