#pragma once
// Orientation updates of the integrator.
//
// Asymmetric bodies: the NO_SQUISH splitting of the free rigid-body rotation (Miller, Eleftheriou,
// Pattnaik, Ndirango, Newns & Martyna 2002, J. Chem. Phys. 116:8649; equivalent to the symplectic
// splitting of Dullweber, Leimkuhler & McLachlan 1997, J. Chem. Phys. 107:5840): the free rotation
// over Δt is composed of exact rotations about single principal axes,
//     R_z(Δt/2) R_y(Δt/2) R_x(Δt) R_y(Δt/2) R_z(Δt/2),
// each of which solves Euler's equations in the body frame exactly for that part of the kinetic
// energy. Each sub-step rotates q and, inversely, the body-frame angular momentum, so the world
// angular momentum is unchanged by construction (exactly conserved for a torque-free body) and the
// energy error stays bounded (time-reversible, symplectic, second order).
//
// Isotropic bodies (single spheres): ω is constant over a free drift, so q is advanced by the exact
// rotation exp(ω Δt / 2) ⊗ q.
#include <cmath>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem::rotation {

// q ← exp(ω dt / 2) ⊗ q, ω in the world frame (rad/s).
inline Quat rotateByWorldOmega(const Quat& q, const Vec3& omega, double dt) {
  const double w2 = omega.squaredNorm();
  const double th2 = 0.25 * w2 * dt * dt;  // (|ω| dt / 2)²
  double c, s;                             // cos θ, sin θ / |ω|
  if (th2 < 1e-4) {                        // θ < 0.01: Taylor, error < θ⁶/720 ≈ 1.4e-15
    c = 1.0 - th2 * (0.5 - th2 / 24.0);
    s = 0.5 * dt * (1.0 - th2 * (1.0 / 6.0 - th2 / 120.0));
  } else {
    const double wn = std::sqrt(w2);
    const double th = 0.5 * wn * dt;
    c = std::cos(th);
    s = std::sin(th) / wn;
  }
  const Quat r(c, s * omega.x(), s * omega.y(), s * omega.z());
  return (r * q).normalized();
}

// cos and sin of a half angle h: by their Taylor series for |h| < 0.01 (the usual DEM step; the
// truncation errors h⁸/8! and h⁹/9! are below 3e-21, under round-off), else from libm.
inline void halfAngleCosSin(double h, double& c, double& s) {
  const double h2 = h * h;
  if (h2 < 1e-4) {
    c = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0 - h2 / 720.0));
    s = h * (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0 - h2 / 5040.0)));
  } else {
    c = std::cos(h);
    s = std::sin(h);
  }
}

// Exact free rotation about body axis k by τ: q ← q ⊗ exp(e_k φ/2), L_b ← R_k(−φ) L_b,
// φ = τ L_b,k / I_k. cos φ and sin φ follow from the half angle (double-angle formulas).
inline void rotateAboutBodyAxis(Quat& q, Vec3& lBody, const Vec3& invInertia, int k, double tau) {
  const double phi = tau * lBody[k] * invInertia[k];
  double ch, sh;
  halfAngleCosSin(0.5 * phi, ch, sh);
  Quat r(ch, 0.0, 0.0, 0.0);
  r.vec()[k] = sh;
  q = q * r;
  const double c = (ch - sh) * (ch + sh), s = 2.0 * sh * ch;
  const int a = (k + 1) % 3, b = (k + 2) % 3;
  const double la = lBody[a], lb = lBody[b];
  lBody[a] = c * la + s * lb;
  lBody[b] = -s * la + c * lb;
}

// NO_SQUISH free rotation over dt; lBody is the angular momentum in the body frame.
inline void noSquish(Quat& q, Vec3& lBody, const Vec3& invInertia, double dt) {
  rotateAboutBodyAxis(q, lBody, invInertia, 2, 0.5 * dt);
  rotateAboutBodyAxis(q, lBody, invInertia, 1, 0.5 * dt);
  rotateAboutBodyAxis(q, lBody, invInertia, 0, dt);
  rotateAboutBodyAxis(q, lBody, invInertia, 1, 0.5 * dt);
  rotateAboutBodyAxis(q, lBody, invInertia, 2, 0.5 * dt);
  q.normalize();
}

}  // namespace armorflow::dem::rotation
