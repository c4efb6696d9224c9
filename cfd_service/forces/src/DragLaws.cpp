#include "armorflow/fluid/DragLaws.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace armorflow::fluid {
namespace {
constexpr double kPi = std::numbers::pi;

// Cd·|w| for the Schiller–Naumann form at Reynolds number Re = ρ d |w| / μ (Re may include a
// porosity factor; pass the matching ρ_eff = factor · ρ). Finite at |w| = 0:
// 24/Re (1 + 0.15 Re^0.687) |w| = 24 μ / (ρ_eff d) (1 + 0.15 Re^0.687).
double schillerNaumannCdTimesSpeed(double Re, double effDensity, double diameter, double viscosity,
                                   double slipSpeed) {
  if (Re > 1000.0) return 0.44 * slipSpeed;
  return 24.0 * viscosity / (effDensity * diameter) * (1.0 + 0.15 * std::pow(Re, 0.687));
}
}  // namespace

double particleReynolds(double diameter, double fluidDensity, double viscosity, double slipSpeed) {
  return fluidDensity * diameter * slipSpeed / viscosity;
}

double sphereVolume(double diameter) { return kPi / 6.0 * diameter * diameter * diameter; }

double stokesDragCoefficient(double /*porosity*/, double diameter, double /*fluidDensity*/,
                             double viscosity, double /*slipSpeed*/) {
  return 3.0 * kPi * viscosity * diameter;
}
Vec3 stokesDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                     const Vec3& relVel) {
  return stokesDragCoefficient(porosity, diameter, fluidDensity, viscosity, relVel.norm()) * relVel;
}

double schillerNaumannCd(double Re) {
  if (Re <= 0.0) return std::numeric_limits<double>::infinity();
  if (Re > 1000.0) return 0.44;
  return 24.0 / Re * (1.0 + 0.15 * std::pow(Re, 0.687));
}
double schillerNaumannDragCoefficient(double /*porosity*/, double diameter, double fluidDensity,
                                      double viscosity, double slipSpeed) {
  const double Re = particleReynolds(diameter, fluidDensity, viscosity, slipSpeed);
  return kPi / 8.0 * fluidDensity * diameter * diameter *
         schillerNaumannCdTimesSpeed(Re, fluidDensity, diameter, viscosity, slipSpeed);
}
Vec3 schillerNaumannDragForce(double porosity, double diameter, double fluidDensity,
                              double viscosity, const Vec3& relVel) {
  return schillerNaumannDragCoefficient(porosity, diameter, fluidDensity, viscosity,
                                        relVel.norm()) *
         relVel;
}

double diFeliceChi(double Rep) {
  // log10(Re_p) → −∞ as Re_p → 0, where χ → 3.7; guard the log explicitly.
  if (!(Rep > 0.0)) return 3.7;
  const double x = 1.5 - std::log10(Rep);
  return 3.7 - 0.65 * std::exp(-0.5 * x * x);
}
double diFeliceCd(double Rep) {
  if (!(Rep > 0.0)) return std::numeric_limits<double>::infinity();
  const double s = 0.63 + 4.8 / std::sqrt(Rep);
  return s * s;
}
double diFeliceDragCoefficient(double porosity, double diameter, double fluidDensity,
                               double viscosity, double slipSpeed) {
  const double Rep = porosity * particleReynolds(diameter, fluidDensity, viscosity, slipSpeed);
  // Cd |w| = (0.63 √Re_p + 4.8)² |w| / Re_p = (0.63 √Re_p + 4.8)² μ / (ε ρ d): finite at |w| = 0.
  const double s = 0.63 * std::sqrt(Rep) + 4.8;
  const double cdTimesSpeed = s * s * viscosity / (porosity * fluidDensity * diameter);
  return 0.125 * kPi * fluidDensity * diameter * diameter *
         std::pow(porosity, 2.0 - diFeliceChi(Rep)) * cdTimesSpeed;
}
Vec3 diFeliceDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                       const Vec3& relVel) {
  return diFeliceDragCoefficient(porosity, diameter, fluidDensity, viscosity, relVel.norm()) *
         relVel;
}

double ergunPressureGradient(double porosity, double diameter, double fluidDensity,
                             double viscosity, double superficialVelocity) {
  const double e = porosity, s = 1.0 - porosity, U = superficialVelocity;
  return 150.0 * viscosity * s * s * U / (e * e * e * diameter * diameter) +
         1.75 * fluidDensity * s * U * std::abs(U) / (e * e * e * diameter);
}
double ergunDragCoefficient(double porosity, double diameter, double fluidDensity, double viscosity,
                            double slipSpeed) {
  // β / (1 − ε), simplified so that ε → 1 stays finite.
  const double betaOverSolid =
      150.0 * (1.0 - porosity) * viscosity / (porosity * diameter * diameter) +
      1.75 * fluidDensity * slipSpeed / diameter;
  return betaOverSolid * sphereVolume(diameter);
}
Vec3 ergunDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                    const Vec3& relVel) {
  return ergunDragCoefficient(porosity, diameter, fluidDensity, viscosity, relVel.norm()) * relVel;
}

double wenYuDragCoefficient(double porosity, double diameter, double fluidDensity, double viscosity,
                            double slipSpeed) {
  const double ReEps = porosity * particleReynolds(diameter, fluidDensity, viscosity, slipSpeed);
  const double cdTimesSpeed =
      schillerNaumannCdTimesSpeed(ReEps, porosity * fluidDensity, diameter, viscosity, slipSpeed);
  return kPi / 8.0 * fluidDensity * diameter * diameter * std::pow(porosity, -1.65) * cdTimesSpeed;
}
Vec3 wenYuDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                    const Vec3& relVel) {
  return wenYuDragCoefficient(porosity, diameter, fluidDensity, viscosity, relVel.norm()) * relVel;
}

double gidaspowDragCoefficient(double porosity, double diameter, double fluidDensity,
                               double viscosity, double slipSpeed) {
  return porosity < 0.8
             ? ergunDragCoefficient(porosity, diameter, fluidDensity, viscosity, slipSpeed)
             : wenYuDragCoefficient(porosity, diameter, fluidDensity, viscosity, slipSpeed);
}
Vec3 gidaspowDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                       const Vec3& relVel) {
  return gidaspowDragCoefficient(porosity, diameter, fluidDensity, viscosity, relVel.norm()) *
         relVel;
}

double huilinGidaspowBlend(double porosity) {
  return 0.5 + std::atan(262.5 * ((1.0 - porosity) - 0.2)) / kPi;
}
double huilinGidaspowDragCoefficient(double porosity, double diameter, double fluidDensity,
                                     double viscosity, double slipSpeed) {
  const double phi = huilinGidaspowBlend(porosity);
  return (1.0 - phi) *
             wenYuDragCoefficient(porosity, diameter, fluidDensity, viscosity, slipSpeed) +
         phi * ergunDragCoefficient(porosity, diameter, fluidDensity, viscosity, slipSpeed);
}
Vec3 huilinGidaspowDragForce(double porosity, double diameter, double fluidDensity,
                             double viscosity, const Vec3& relVel) {
  return huilinGidaspowDragCoefficient(porosity, diameter, fluidDensity, viscosity, relVel.norm()) *
         relVel;
}

}  // namespace armorflow::fluid
