#pragma once
// The registry of optional force contributions: one checked-in table (OptionalForceRegistry.cpp)
// of name, on/off accessor into ForceSettings, apply function and one-line description. The
// model applies the enabled entries in table order after the mean drag, pressure-gradient and
// buoyancy forces; wall_correction comes first because it modifies the drag that the others
// (turbulent_dispersion) reuse.
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "armorflow/fluid/DragLawRegistry.hpp"
#include "armorflow/fluid/ForceSettings.hpp"
#include "armorflow/fluid/ParticleForce.hpp"
#include "armorflow/fluid/ParticleMemory.hpp"
#include "armorflow/fluid/ParticleState.hpp"

namespace armorflow::fluid {

// Fluid quantities at the particle position (interpolated with the configured stencil).
struct FluidSample {
  double porosity = 1.0;                                       // -, after clamping to minPorosity
  Vec3 velocity = Vec3::Zero();                                // m/s, interstitial
  Vec3 pressureGradient = Vec3::Zero();                        // Pa/m, dynamic pressure
  Vec3 vorticity = Vec3::Zero();                               // 1/s
  Eigen::Matrix3d velocityGradient = Eigen::Matrix3d::Zero();  // J_ij = ∂u_i/∂x_j, 1/s
  Vec3 acceleration = Vec3::Zero();                            // m/s², Du/Dt
  double k = 0.0;                                              // m²/s²
  double epsilon = 0.0;  // m²/s³ (0 when the field has none)
};

// Everything one contribution may use for one particle.
struct ForceContext {
  const ForceSettings& settings;
  const ParticleState& particle;
  const FluidSample& fluid;
  double density;    // kg/m³
  double viscosity;  // Pa·s
  double time;       // s
  // The particle's state at the previous distinct time (invalid for a new particle).
  const ParticleSnapshot& previous;
  DragCoefficientFn dragLaw;
  Vec3 relVel;  // u − v, m/s
  // Wall correction (identity unless wall_correction set it): the drag component along
  // wallNormal is multiplied by normalFactor, the rest by parallelFactor.
  Vec3 wallNormal = Vec3::Zero();
  double parallelFactor = 1.0;
  double normalFactor = 1.0;

  // Drag for relative velocity w: law × correction factor × wall correction (N).
  Vec3 drag(const Vec3& w) const;
};

using OptionalForceFn = void (*)(ForceContext& ctx, ParticleMemory& memory, ParticleForce& out);

struct OptionalForceEntry {
  std::string_view name;
  bool (*enabled)(const ForceSettings&);
  void (*setEnabled)(ForceSettings&, bool);
  OptionalForceFn apply;
  std::string_view description;
};

std::span<const OptionalForceEntry> optionalForceRegistry();
std::vector<std::string> optionalForceNames();
// The entry named `name`; an unknown name throws armorflow::Error(Config) listing valid names.
const OptionalForceEntry& findOptionalForce(std::string_view name);
// Switches a contribution on or off by name (diagnosis / calibration tools).
void setOptionalForceEnabled(ForceSettings& settings, std::string_view name, bool on);

}  // namespace armorflow::fluid
