#pragma once
// Settings of the fluid-particle force model: a plain struct (filled from the config by
// readForceSettings, or directly by tests and tools). Units SI. Field names follow the config keys
// (docs/forces.md), e.g. addedMass.coefficient ↔ "added_mass.coefficient".
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "armorflow/common/GridSpec.hpp"
#include "armorflow/fluid/Interpolation.hpp"

namespace armorflow::fluid {

// A plane wall for the wall correction: a point on it and the normal pointing into the fluid.
struct WallPlane {
  Vec3 point = Vec3::Zero();   // m
  Vec3 normal{0.0, 0.0, 1.0};  // unit normal into the fluid (normalised on use)
};

// How much of the turbulent velocity scale loads a particle (turbulent_dispersion.admittance).
enum class Admittance {
  None,     // all of σ = √(2k/3)
  Vickery,  // σ √R(√A / L), Vickery's (1965) admittance with the von Kármán spectrum
};
std::string_view toString(Admittance a);
// "none" or "vickery"; anything else throws armorflow::Error(Config) listing both.
Admittance admittanceFromString(std::string_view name);

struct ForceSettings {
  std::string dragLaw = "di_felice";  // a name from dragLawRegistry()
  double dragCorrectionFactor = 1.0;  // -, multiplies drag and turbulent drag (calibration)
  // The drag's reaction on the fluid, -beta (u - v), with beta u implicit in the momentum
  // equation (Xiao & Sun 2011, Commun. Comput. Phys. 9:297; CFDEMcoupling's Ksl): an explicit
  // source is unstable once beta dt / (rho eps V_cell) > 2, which a stone at low porosity reaches
  // at 1.7 m/s.
  bool semiImplicitDrag = true;
  // In the pre-flow the fluid feels the drag of the particles held at rest (v = 0), so the
  // developed flow that the one-way stage imposes is the flow through the bed. Without it the
  // held bed is porosity only: the flow passes through the layer unhindered, and a 1:3 flume
  // layer got 4.7 times the two-way drag in the one-way stage (docs/flume.md).
  bool heldBedDrag = true;
  InterpolationMethod interpolation = InterpolationMethod::Centre;
  // Porosity below this is raised to it for the force laws (and counted): the laws are not
  // meant for ε → 0 and the seed paper's model became unstable below ≈ 0.2.
  double minPorosity = 0.2;
  bool pressureGradient = true;  // −V ∇p_d
  bool buoyancy = true;          // −ρ V g

  struct Lift {
    bool enabled = false;      // Saffman–Mei
    double coefficient = 1.0;  // -, C_L: the Saffman–Mei force times this (calibration, diagnosis)
  } lift;
  struct BedLift {
    bool enabled = false;      // Wiberg & Smith (1985) high-Re lift from the shear across a stone
    double coefficient = 0.2;  // C_L, - (Chepil 1958; 0.178 measured by Einstein & El-Samni 1949)
  } bedLift;
  struct AddedMass {
    bool enabled = false;
    double coefficient = 0.5;  // C_m, - (0.5 for an isolated sphere)
  } addedMass;
  struct History {
    bool enabled = false;
    double window = 0.1;            // s, length of the history kept
    std::size_t maxSamples = 1000;  // per particle; the oldest are dropped beyond it
  } history;
  struct WallCorrection {
    bool enabled = false;
    std::vector<WallPlane> walls;  // the nearest wall is used
    double minGap = 0.01;          // -, gap (h − a)/a is clamped to at least this
  } wallCorrection;
  struct TurbulentDispersion {
    bool enabled = false;
    double correlationTime = 0.05;  // s, Lagrangian correlation time T_L of u'
    std::uint64_t seed = 20240611;  // RNG seed (counter-based: seed, particle id, draw)
    // How much of σ = √(2k/3) loads a particle: "none" (all of it) or "vickery": σ √R(√A / L)
    // with R the aerodynamic admittance's variance factor and L = C_μ^{3/4} k^{3/2}/ε the local
    // turbulence length (ForceLaws.hpp): eddies smaller than the stone (the pore-scale turbulence
    // inside a layer) average out over its face. "vickery" needs ε in the flow field (k–ε).
    Admittance admittance = Admittance::None;
  } turbulentDispersion;
  struct RotationalDrag {
    bool enabled = false;  // Stokes rotational torque
  } rotationalDrag;
};

// Throws armorflow::Error(Config) naming the first bad field, its value and what was expected.
void validateForceSettings(const ForceSettings& settings);

// True when the turbulent-dispersion force filters u' by the admittance (needs ε per cell).
bool usesTurbulentAdmittance(const ForceSettings& settings);

}  // namespace armorflow::fluid
