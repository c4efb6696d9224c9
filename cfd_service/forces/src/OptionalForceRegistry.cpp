#include "armorflow/fluid/OptionalForceRegistry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "armorflow/common/Error.hpp"
#include "armorflow/fluid/ForceLaws.hpp"

namespace armorflow::fluid {

Vec3 ForceContext::drag(const Vec3& w) const {
  const double beta = settings.dragCorrectionFactor *
                      dragLaw(fluid.porosity, particle.diameter, density, viscosity, w.norm());
  if (parallelFactor == 1.0 && normalFactor == 1.0) return beta * w;
  const Vec3 wn = w.dot(wallNormal) * wallNormal;
  return beta * (normalFactor * wn + parallelFactor * (w - wn));
}

namespace {

// ---- wall_correction: Faxén (parallel) and Brenner (normal) factors for the nearest wall.
void applyWallCorrection(ForceContext& ctx, ParticleMemory&, ParticleForce& out) {
  const auto& walls = ctx.settings.wallCorrection.walls;
  if (walls.empty()) return;
  const double a = 0.5 * ctx.particle.diameter;
  double best = std::numeric_limits<double>::infinity();
  Vec3 bestNormal = Vec3::UnitZ();
  for (const auto& wall : walls) {
    const Vec3 n = wall.normal.normalized();
    const double h = (ctx.particle.position - wall.point).dot(n);
    if (h < best) {
      best = h;
      bestNormal = n;
    }
  }
  // A centre behind the wall or in contact is treated as the closest allowed gap.
  const double ratio = std::max(best / a, 1.0 + ctx.settings.wallCorrection.minGap);
  ctx.wallNormal = bestNormal;
  ctx.parallelFactor = faxenParallelFactor(ratio);
  ctx.normalFactor = brennerNormalFactor(ratio);
  out.drag = ctx.drag(ctx.relVel);
  const double w2 = ctx.relVel.squaredNorm();
  if (w2 > 0.0) out.dragCoefficient = out.drag.dot(ctx.relVel) / w2;
}

// ---- turbulent_dispersion: u' = σ z, z a unit-variance OU process per particle.
void applyTurbulentDispersion(ForceContext& ctx, ParticleMemory& memory, ParticleForce& out) {
  const auto& s = ctx.settings.turbulentDispersion;
  const ParticleSnapshot& base = ctx.previous;
  Vec3 z;
  std::uint64_t draws = 0;
  if (base.valid) {
    const Vec3 xi = standardNormal3(s.seed, ctx.particle.id, base.turbulentDraws);
    z = ornsteinUhlenbeckStep(base.turbulentZ, ctx.time - base.time, s.correlationTime, xi);
    draws = base.turbulentDraws + 1;
  } else {
    z = standardNormal3(s.seed, ctx.particle.id, 0);  // stationary start
    draws = 1;
  }
  memory.current.turbulentZ = z;
  memory.current.turbulentDraws = draws;
  double sigma = turbulentVelocityScale(ctx.fluid.k);
  if (s.admittance == Admittance::Vickery && sigma > 0.0) {
    const double length = turbulentLengthScale(ctx.fluid.k, ctx.fluid.epsilon);
    sigma *= std::sqrt(admittanceVarianceFactor(sphereFrontalSize(ctx.particle.diameter) / length));
  }
  const Vec3 uPrime = sigma * z;
  out.turbulent = ctx.drag(ctx.relVel + uPrime) - out.drag;
}

void applyLift(ForceContext& ctx, ParticleMemory&, ParticleForce& out) {
  out.lift = ctx.settings.lift.coefficient * saffmanMeiLiftForce(ctx.particle.diameter, ctx.density,
                                                                 ctx.viscosity, ctx.relVel,
                                                                 ctx.fluid.vorticity);
}

void applyBedLift(ForceContext& ctx, ParticleMemory&, ParticleForce& out) {
  out.bedLift = bedLiftForce(ctx.settings.bedLift.coefficient, ctx.particle.diameter, ctx.density,
                             ctx.relVel, ctx.fluid.velocityGradient);
}

void applyAddedMass(ForceContext& ctx, ParticleMemory&, ParticleForce& out) {
  Vec3 particleAcc = Vec3::Zero();
  if (ctx.previous.valid && ctx.time > ctx.previous.time)
    particleAcc = (ctx.particle.velocity - ctx.previous.velocity) / (ctx.time - ctx.previous.time);
  out.addedMass = addedMassForce(ctx.settings.addedMass.coefficient, ctx.particle.volume,
                                 ctx.density, ctx.fluid.acceleration, particleAcc);
}

void applyHistory(ForceContext& ctx, ParticleMemory& memory, ParticleForce& out) {
  auto& h = memory.history;
  // Drop samples at or after the evaluation time (a repeated or redone step), then append.
  while (!h.empty() && h.back().time >= ctx.time) h.pop_back();
  h.push_back({ctx.time, ctx.relVel});
  const auto& s = ctx.settings.history;
  while (h.size() > 1 && (ctx.time - h.front().time > s.window || h.size() > s.maxSamples))
    h.pop_front();
  std::vector<double> times(h.size());
  std::vector<Vec3> w(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    times[i] = h[i].time;
    w[i] = h[i].relVel;
  }
  out.history = bassetHistoryForce(ctx.particle.diameter, ctx.density, ctx.viscosity, times, w);
}

void applyRotationalDrag(ForceContext& ctx, ParticleMemory&, ParticleForce& out) {
  out.torque += rotationalDragTorque(ctx.particle.diameter, ctx.viscosity,
                                     ctx.particle.angularVelocity, ctx.fluid.vorticity);
}

// The table, in evaluation order.
constexpr std::array kOptionalForces{
    OptionalForceEntry{
        "wall_correction", [](const ForceSettings& s) { return s.wallCorrection.enabled; },
        [](ForceSettings& s, bool on) { s.wallCorrection.enabled = on; }, &applyWallCorrection,
        "Faxen (parallel) / Brenner (normal) Stokes-drag factors for the nearest plane wall"},
    OptionalForceEntry{
        "turbulent_dispersion",
        [](const ForceSettings& s) { return s.turbulentDispersion.enabled; },
        [](ForceSettings& s, bool on) { s.turbulentDispersion.enabled = on; },
        &applyTurbulentDispersion,
        "drag of u' = sqrt(2k/3) z, z a seeded unit Ornstein-Uhlenbeck process (time T_L)"},
    OptionalForceEntry{"lift", [](const ForceSettings& s) { return s.lift.enabled; },
                       [](ForceSettings& s, bool on) { s.lift.enabled = on; }, &applyLift,
                       "Saffman (1965) shear lift with the Mei (1992) finite-Re correction"},
    OptionalForceEntry{
        "bed_lift", [](const ForceSettings& s) { return s.bedLift.enabled; },
        [](ForceSettings& s, bool on) { s.bedLift.enabled = on; }, &applyBedLift,
        "Wiberg-Smith (1985) high-Re lift from the shear across a stone, C_L of Chepil (1958)"},
    OptionalForceEntry{"added_mass", [](const ForceSettings& s) { return s.addedMass.enabled; },
                       [](ForceSettings& s, bool on) { s.addedMass.enabled = on; }, &applyAddedMass,
                       "C_m rho V (Du/Dt - dv/dt), C_m = 0.5 by default"},
    OptionalForceEntry{"history", [](const ForceSettings& s) { return s.history.enabled; },
                       [](ForceSettings& s, bool on) { s.history.enabled = on; }, &applyHistory,
                       "Basset history force, windowed piecewise-linear kernel per particle"},
    OptionalForceEntry{
        "rotational_drag", [](const ForceSettings& s) { return s.rotationalDrag.enabled; },
        [](ForceSettings& s, bool on) { s.rotationalDrag.enabled = on; }, &applyRotationalDrag,
        "Stokes rotational torque pi mu d^3 (omega/2 - Omega_p)"},
};

}  // namespace

std::span<const OptionalForceEntry> optionalForceRegistry() { return kOptionalForces; }

std::vector<std::string> optionalForceNames() {
  std::vector<std::string> names;
  for (const auto& e : kOptionalForces) names.emplace_back(e.name);
  return names;
}

const OptionalForceEntry& findOptionalForce(std::string_view name) {
  for (const auto& e : kOptionalForces)
    if (e.name == name) return e;
  std::string valid;
  for (const auto& e : kOptionalForces) valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  throw configError("unknown optional force '" + std::string(name) + "'; valid: " + valid);
}

void setOptionalForceEnabled(ForceSettings& settings, std::string_view name, bool on) {
  findOptionalForce(name).setEnabled(settings, on);
}

}  // namespace armorflow::fluid
