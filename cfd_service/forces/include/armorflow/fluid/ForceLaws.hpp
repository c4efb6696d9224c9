#pragma once
// Fluid forces other than drag, as plain functions of plain values (SI units). u is the
// interstitial fluid velocity at the particle, v the particle velocity, w = u − v the relative
// velocity, ω = ∇ × u the fluid vorticity.
#include <cstdint>
#include <span>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fluid {

// ---------------------------------------------------------------------------- pressure, gravity

// Pressure-gradient force F = −V ∇p_d (N), V the particle volume (m³), ∇p_d (Pa/m) the gradient of
// the DYNAMIC pressure p_d = p − ρ g·x that the CFD solves for (Anderson & Jackson 1967; Zhou et
// al. 2010, model A). The hydrostatic part of −V ∇p is the buoyancy below.
Vec3 pressureGradientForce(double volume, const Vec3& dynamicPressureGradient);

// Buoyancy (Archimedes) F = −ρ_f V g (N), g the gravity vector (m/s², e.g. (0, 0, −9.81)).
// Explicit because the CFD works with the dynamic pressure.
Vec3 buoyancyForce(double volume, double fluidDensity, const Vec3& gravity);

// ---------------------------------------------------------------------------- lift

// Mei (1992), Int. J. Multiphase Flow 18(1):145–147, correction of Saffman's lift to finite Re:
// with Re_p = ρ d |w| / μ, Re_s = ρ d² |ω| / μ, β = Re_s / (2 Re_p):
// C = (1 − 0.3314 √β) exp(−Re_p / 10) + 0.3314 √β for Re_p ≤ 40, C = 0.0524 √(β Re_p) above.
// C → 1 as Re_p → 0 (Saffman's limit).
double meiLiftCorrection(double Rep, double Res);

// Saffman (1965), J. Fluid Mech. 22:385–400, "The lift on a small sphere in a slow shear flow",
// with Mei's (1992) correction: F = 1.615 d² √(ρ μ / |ω|) C(Re_p, Re_s) (w × ω) (N).
// Zero when |ω| = 0 or |w| = 0.
Vec3 saffmanMeiLiftForce(double diameter, double fluidDensity, double viscosity, const Vec3& relVel,
                         const Vec3& vorticity);

// Lift on a stone in the shear near a bed at high Reynolds number (the pressure difference between
// its faster- and slower-flowing sides), Wiberg & Smith (1985), J. Geophys. Res. 90(C4):7341–7354:
// F_L = ½ ρ C_L A (u_T² − u_B²), u_T and u_B the relative velocities at the stone's top and bottom
// (d apart), A = π d²/4; C_L = 0.2 (Chepil 1958; Einstein & El-Samni 1949, Rev. Mod. Phys. 21:520,
// measured 0.178 on a bed of hemispheres). Written for any orientation with the velocity gradient
// J (J_ij = ∂u_i/∂x_j, 1/s) at the centre: over d, u_T² − u_B² = d ∂|w|²/∂n = 2 d n·(Jᵀ w), and
// the lift points where |w|² grows fastest across the flow, so F = ρ C_L A d (Jᵀw)_⊥ with (·)_⊥
// the part perpendicular to w (N). Exact for a linear shear profile across the stone. Zero in
// uniform flow and for w = 0.
Vec3 bedLiftForce(double coefficient, double diameter, double fluidDensity, const Vec3& relVel,
                  const Eigen::Matrix3d& velocityGradient);

// ---------------------------------------------------------------------------- added mass

// Added (virtual) mass, Auton, Hunt & Prud'homme (1988), J. Fluid Mech. 197:241–257; Maxey &
// Riley (1983): F = C_m ρ_f V (Du/Dt − dv/dt) (N), C_m = 0.5 for an isolated sphere, Du/Dt the
// fluid acceleration following the fluid (m/s²), dv/dt the particle acceleration (m/s²).
Vec3 addedMassForce(double coefficient, double volume, double fluidDensity,
                    const Vec3& fluidAcceleration, const Vec3& particleAcceleration);

// ---------------------------------------------------------------------------- history (Basset)

// Basset (1888) / Boussinesq history force, Maxey & Riley (1983), Phys. Fluids 26:883:
// F(t) = (3/2) d² √(π ρ μ) ∫_{t0}^{t} (dw/dτ) / √(t − τ) dτ. Returns the prefactor
// (3/2) d² √(π ρ μ) (N·s^(1/2)/(m/s)).
double bassetCoefficient(double diameter, double fluidDensity, double viscosity);

// The history integral ∫ (dw/dτ) / √(t − τ) dτ (m/s^(3/2)) at t = times.back() for w given at the
// (strictly increasing) times, taken piecewise linear between samples; each interval is
// integrated exactly, so the 1/√ singularity at τ = t needs no special treatment (the
// "trapezoidal window" of e.g. van Hinsberg et al. 2011, J. Comput. Phys. 230:1465, without
// their exponential tail). Samples before the window are simply not passed in. No jump term at
// the first sample: the particle is assumed to have been in equilibrium before it.
Vec3 bassetHistoryIntegral(std::span<const double> times, std::span<const Vec3> relVel);

// F = bassetCoefficient · bassetHistoryIntegral (N).
Vec3 bassetHistoryForce(double diameter, double fluidDensity, double viscosity,
                        std::span<const double> times, std::span<const Vec3> relVel);

// ---------------------------------------------------------------------------- wall corrections

// Stokes-drag multipliers for a sphere of radius a whose centre is at distance h (> a) from a
// plane wall; both → 1 as h/a → ∞.
// Parallel motion, Faxén (1923), as given by Happel & Brenner (1965) eq. 7-4.39:
// λ∥ = 1 / (1 − 9/16 (a/h) + 1/8 (a/h)³ − 45/256 (a/h)⁴ − 1/16 (a/h)⁵).
double faxenParallelFactor(double distanceOverRadius);
// Motion normal to the wall, Brenner (1961), Chem. Eng. Sci. 16:242–251, exact series
// λ⊥ = (4/3) sinh α Σ_{n≥1} n(n+1) / ((2n−1)(2n+3)) ·
//      [ (2 sinh((2n+1)α) + (2n+1) sinh 2α) / (4 sinh²((n+½)α) − (2n+1)² sinh² α) − 1 ],
// α = arcosh(h/a). Diverges like a/(h − a) at contact.
double brennerNormalFactor(double distanceOverRadius);

// ---------------------------------------------------------------------------- turbulence

// Isotropic turbulent velocity scale σ = √(2k/3) (m/s) from the turbulent kinetic energy k (m²/s²).
double turbulentVelocityScale(double k);

// Integral length scale of k–ε turbulence, L = C_μ^{3/4} k^{3/2} / ε (m), k in m²/s², ε in
// m²/s³ (Pope 2000, §10.4; the mixing length of the standard model's inlet and wall relations).
// Returns +∞ for ε ≤ 0 with k > 0 (no dissipation: eddies without bound), 0 for k ≤ 0.
double turbulentLengthScale(double k, double epsilon, double cmu = 0.09);

// Fraction of the turbulent velocity variance that a body of frontal size √A feels as a load in
// turbulence of integral length L, x = √A / L (aerodynamic admittance):
// R(x) = ∫₀^∞ χ²(f) S(f) df / ∫₀^∞ S(f) df, S the von Kármán spectrum of the longitudinal velocity,
// S(f) = 4 / (1 + 70.8 f²)^{5/6} with f = n L / U (ESDU 85020), and χ² Vickery's (1965)
// admittance of a bluff body, χ²(f) = 1 / (1 + (2 x f)^{4/3})² (Davenport 1961's form, as in
// Holmes, Wind Loading of Structures, 3rd ed., §4.6). R(0) = 1; R decreases monotonically; for
// small x, 1 − R ∝ x^{2/3} (the inertial range beyond f = 1/(2x) is lost); for large x,
// R → 2 · (3/4) B(3/4, 5/4) / x = 1.666/x: eddies much smaller than the body average out over
// its face. Tabulated once (log-spaced, quadrature error < 1e-6), interpolated in log–log.
double admittanceVarianceFactor(double sizeOverLength);

// Frontal size of a sphere for the admittance, √A = √(π/4) d (m).
double sphereFrontalSize(double diameter);

// Three independent standard normal numbers from a counter-based generator (SplitMix64 hash of
// seed, particle id and draw number, then Box–Muller). Stateless: the same (seed, id, draw) gives
// the same numbers on every platform with IEEE doubles and a correctly rounded libm log/cos/sin,
// independent of particle order or process count.
Vec3 standardNormal3(std::uint64_t seed, std::uint64_t id, std::uint64_t draw);

// One step of a unit-variance Ornstein–Uhlenbeck process with correlation time T (s):
// z' = a z + √(1 − a²) ξ, a = exp(−Δt / T). The fluctuation seen by the particle is u' = σ z
// (discrete random walk, Gosman & Ioannides 1983 with a continuous correlation; Sommerfeld 2001).
Vec3 ornsteinUhlenbeckStep(const Vec3& z, double dt, double correlationTime, const Vec3& xi);

// ---------------------------------------------------------------------------- rotation

// Rotational (Stokes) drag torque on a sphere, T = π μ d³ (½ ω − Ω_p) (N·m), Ω_p the particle
// angular velocity (rad/s) and ½ ω the local fluid rotation rate (Happel & Brenner 1965). Valid
// for small rotational Reynolds numbers only.
Vec3 rotationalDragTorque(double diameter, double viscosity, const Vec3& particleAngularVelocity,
                          const Vec3& vorticity);

}  // namespace armorflow::fluid
