#pragma once
// Drag correlations for a sphere (or a volume-equivalent sphere) in a fluid, as plain functions of
// plain values. SI units throughout: porosity ε (fluid volume fraction, -), diameter d (m,
// volume-equivalent), fluid density ρ (kg/m³), dynamic viscosity μ (Pa·s), slip speed |u − v| (m/s)
// with u the interstitial (physical) fluid velocity and v the particle velocity.
//
// Every law is given twice:
//  - `xxxDragCoefficient(...)` returns β_p (kg/s), the per-particle momentum-exchange coefficient
//    with F_drag = β_p (u − v); written so that it stays finite at zero slip (for semi-implicit
//    coupling, the CFD needs β_p, not F);
//  - `xxxDragForce(...)` returns the force vector F_drag (N) on the particle.
//
// "Drag" here is the part of the fluid force that is NOT the pressure-gradient force −V ∇p
// (Zhou et al. 2010, "model A"; CFDEMcoupling modelType "A"). For the bed correlations (Ergun,
// Wen–Yu, Gidaspow) the per-particle coefficient follows from the volumetric exchange coefficient
// β (kg/(m³·s)) of Gidaspow (1994) as β_p = β V_p / (1 − ε), V_p = π d³ / 6.
#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fluid {

// Particle Reynolds number Re = ρ d |u − v| / μ (no porosity factor).
double particleReynolds(double diameter, double fluidDensity, double viscosity, double slipSpeed);

// Volume of a sphere of diameter d (m³).
double sphereVolume(double diameter);

// ---------------------------------------------------------------------------- single sphere

// Stokes (1851): F = 3 π μ d (u − v); creeping flow around an isolated sphere (Re ≲ 0.1).
// Porosity is ignored.
double stokesDragCoefficient(double porosity, double diameter, double fluidDensity,
                             double viscosity, double slipSpeed);
Vec3 stokesDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                     const Vec3& relVel);

// Schiller & Naumann (1933), Z. Ver. Dtsch. Ing. 77:318–320 (as given by Clift, Grace & Weber
// 1978): Cd = 24/Re (1 + 0.15 Re^0.687) for Re ≤ 1000, Cd = 0.44 above (Newton regime).
// Returns +inf at Re = 0 (use the coefficient form there).
double schillerNaumannCd(double Re);
// Isolated sphere: F = (π/8) Cd ρ d² |u − v| (u − v), Re = ρ d |u − v| / μ. Porosity is ignored.
double schillerNaumannDragCoefficient(double porosity, double diameter, double fluidDensity,
                                      double viscosity, double slipSpeed);
Vec3 schillerNaumannDragForce(double porosity, double diameter, double fluidDensity,
                              double viscosity, const Vec3& relVel);

// ---------------------------------------------------------------------------- suspensions / beds

// Di Felice (1994), Int. J. Multiphase Flow 20(1):153–159, "The voidage function for fluid–particle
// interaction systems". Re_p = ε ρ d |u − v| / μ; Cd = (0.63 + 4.8/√Re_p)² (Dallavalle);
// χ = 3.7 − 0.65 exp(−(1.5 − log10 Re_p)² / 2); F = (1/8) Cd ρ π d² ε^(2−χ) |u − v| (u − v).
double diFeliceChi(double Rep);
double diFeliceCd(double Rep);
double diFeliceDragCoefficient(double porosity, double diameter, double fluidDensity,
                               double viscosity, double slipSpeed);
Vec3 diFeliceDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                       const Vec3& relVel);

// Ergun (1952), Chem. Eng. Prog. 48(2):89–94: pressure gradient through a packed bed,
// ΔP/L = 150 μ (1−ε)² U / (ε³ d²) + 1.75 ρ (1−ε) U² / (ε³ d), U the superficial velocity
// (m/s). Returns ΔP/L in Pa/m (reference check value: d = 8e-4, ε = 0.4, U = 1e-3, ρ = 1000,
// μ = 1e-3 → 1338.867 Pa/m).
double ergunPressureGradient(double porosity, double diameter, double fluidDensity,
                             double viscosity, double superficialVelocity);
// Ergun as an exchange coefficient (Gidaspow 1994, eq. 5.64, model A):
// β = 150 (1−ε)² μ / (ε d²) + 1.75 (1−ε) ρ |u − v| / d, so β_p = V_p [150 (1−ε) μ / (ε d²) +
// 1.75 ρ |u − v| / d].
double ergunDragCoefficient(double porosity, double diameter, double fluidDensity, double viscosity,
                            double slipSpeed);
Vec3 ergunDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                    const Vec3& relVel);

// Wen & Yu (1966), Chem. Eng. Prog. Symp. Ser. 62:100–111, in the form of Gidaspow (1994),
// "Multiphase Flow and Fluidization", eq. 5.65: Re_ε = ε ρ d |u − v| / μ,
// Cd = 24/Re_ε (1 + 0.15 Re_ε^0.687) for Re_ε < 1000, 0.44 above;
// β = (3/4) Cd ε (1−ε) ρ |u − v| ε^(−2.65) / d, so β_p = (3/4) Cd ρ |u − v| ε^(−1.65) V_p / d
// = (π/8) Cd ρ d² |u − v| ε^(−1.65). (The project reference README writes the coefficient
// without the ε(1−ε) factor; the per-particle force is the same, see docs/forces.md.)
double wenYuDragCoefficient(double porosity, double diameter, double fluidDensity, double viscosity,
                            double slipSpeed);
Vec3 wenYuDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                    const Vec3& relVel);

// Gidaspow (1994) blend: Ergun for ε < 0.8, Wen–Yu for ε ≥ 0.8 (discontinuous at 0.8).
double gidaspowDragCoefficient(double porosity, double diameter, double fluidDensity,
                               double viscosity, double slipSpeed);
Vec3 gidaspowDragForce(double porosity, double diameter, double fluidDensity, double viscosity,
                       const Vec3& relVel);

// Huilin & Gidaspow (2003), Ind. Eng. Chem. Res. 42:2390–2398: smooth blend
// φ = 1/2 + arctan(262.5 (ε_s − 0.2)) / π, ε_s = 1 − ε; β = (1 − φ) β_WenYu + φ β_Ergun.
double huilinGidaspowBlend(double porosity);
double huilinGidaspowDragCoefficient(double porosity, double diameter, double fluidDensity,
                                     double viscosity, double slipSpeed);
Vec3 huilinGidaspowDragForce(double porosity, double diameter, double fluidDensity,
                             double viscosity, const Vec3& relVel);

}  // namespace armorflow::fluid
