#include "armorflow/fluid/ParticleForceModel.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <istream>
#include <optional>
#include <ostream>

#include "armorflow/common/Error.hpp"
#include "armorflow/fluid/ForceLaws.hpp"
#include "armorflow/fluid/GridDerivatives.hpp"
#include "armorflow/fluid/Interpolation.hpp"
#include "armorflow/fluid/OptionalForceRegistry.hpp"

namespace armorflow::fluid {
namespace {

[[noreturn]] void notFinite(std::uint64_t id, const char* what, const std::string& value,
                            double time) {
  throw numericalError(fmt() << "fluid force on particle " << id << ": " << what
                             << " is not finite (" << value << ") at t = " << time << " s");
}
std::string text(const Vec3& v) {
  return fmt() << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
}
std::string text(double v) { return fmt() << v; }
void checkFinite(const Vec3& v, std::uint64_t id, const char* what, double time) {
  if (!v.allFinite()) notFinite(id, what, text(v), time);
}
void checkFinite(double v, std::uint64_t id, const char* what, double time) {
  if (!std::isfinite(v)) notFinite(id, what, text(v), time);
}

template <class T>
void checkSize(const std::vector<T>& v, std::size_t cells, const char* name, bool optional) {
  if ((optional && v.empty()) || v.size() == cells) return;
  throw Error(ExitCode::Peer, fmt() << "flow field: '" << name << "' has " << v.size()
                                    << " values, expected " << cells << " (one per cell)"
                                    << (optional ? " or none" : ""));
}

// Fields derived from the flow once per call, only those the enabled forces need.
struct DerivedFields {
  const std::vector<Vec3>* pressureGradient = nullptr;
  std::vector<Vec3> ownPressureGradient;
  std::vector<Vec3> vorticity;
  std::vector<Eigen::Matrix3d> velocityGradient;
  std::vector<Vec3> acceleration;
};

// ---- binary stream helpers (host byte order; a checkpoint is read back on the same machine)
template <class T>
void put(std::ostream& os, const T& v) {
  os.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
void put(std::ostream& os, const Vec3& v) {
  for (int i = 0; i < 3; ++i) put(os, v[i]);
}
template <class T>
void get(std::istream& is, T& v) {
  if (!is.read(reinterpret_cast<char*>(&v), sizeof(T)))
    throw ioError("fluid force state: stream ended early");
}
void get(std::istream& is, Vec3& v) {
  for (int i = 0; i < 3; ++i) get(is, v[i]);
}
void put(std::ostream& os, const ParticleSnapshot& s) {
  put(os, static_cast<std::uint8_t>(s.valid));
  put(os, s.time);
  put(os, s.velocity);
  put(os, s.turbulentZ);
  put(os, s.turbulentDraws);
}
void get(std::istream& is, ParticleSnapshot& s) {
  std::uint8_t valid = 0;
  get(is, valid);
  s.valid = valid != 0;
  get(is, s.time);
  get(is, s.velocity);
  get(is, s.turbulentZ);
  get(is, s.turbulentDraws);
}
constexpr char kMagic[8] = {'A', 'F', 'F', 'O', 'R', 'C', 'E', '1'};

}  // namespace

ParticleForceModel::ParticleForceModel(ForceSettings settings) : settings_(std::move(settings)) {
  validateForceSettings(settings_);
  dragLaw_ = findDragLaw(settings_.dragLaw).coefficient;
}

void ParticleForceModel::compute(const FlowField& flow, const std::vector<ParticleState>& particles,
                                 double time, double dt, std::vector<ParticleForce>& out) {
  if (!std::isfinite(time) || !(dt > 0.0) || !std::isfinite(dt))
    throw numericalError(fmt() << "fluid forces: bad time " << time << " s or step " << dt
                               << " s (expected finite time and step > 0)");
  if (!(flow.density > 0.0) || !(flow.viscosity > 0.0) || !std::isfinite(flow.density) ||
      !std::isfinite(flow.viscosity) || !flow.gravity.allFinite())
    throw numericalError(fmt() << "fluid forces: bad fluid properties at t = " << time
                               << " s: density " << flow.density << " kg/m³, viscosity "
                               << flow.viscosity << " Pa·s, gravity " << text(flow.gravity));
  const GridSpec& grid = flow.grid;
  const std::size_t cells = grid.cellCount();
  checkSize(flow.velocity, cells, "velocity", false);
  checkSize(flow.pressure, cells, "pressure", true);
  checkSize(flow.pressureGradient, cells, "pressureGradient", true);
  checkSize(flow.porosity, cells, "porosity", true);
  checkSize(flow.k, cells, "k", true);
  checkSize(flow.epsilon, cells, "epsilon", true);
  checkSize(flow.velocityOld, cells, "velocityOld", true);

  const auto& S = settings_;
  DerivedFields fields;
  const bool usePressureGradient =
      S.pressureGradient && !(flow.pressureGradient.empty() && flow.pressure.empty());
  if (usePressureGradient) {
    if (!flow.pressureGradient.empty()) {
      fields.pressureGradient = &flow.pressureGradient;
    } else {
      fields.ownPressureGradient = cellGradient(grid, flow.pressure);
      fields.pressureGradient = &fields.ownPressureGradient;
    }
  }
  if (S.bedLift.enabled) fields.velocityGradient = cellVelocityGradient(grid, flow.velocity);
  if (S.lift.enabled || S.rotationalDrag.enabled)  // from the gradient if the bed lift made one
    fields.vorticity = S.bedLift.enabled ? cellVorticity(fields.velocityGradient)
                                         : cellVorticity(grid, flow.velocity);
  if (S.addedMass.enabled)
    fields.acceleration =
        cellMaterialAcceleration(grid, flow.velocity, flow.velocityOld, flow.dtOld);
  if (S.turbulentDispersion.enabled && flow.k.empty())
    log_.warning("turbulent_dispersion is on but the flow field has no k: u' = 0");
  if (usesTurbulentAdmittance(S) && flow.epsilon.empty())
    throw configError(
        "turbulent_dispersion.admittance = vickery needs the turbulence dissipation rate epsilon "
        "in the flow field, and this one has none (expected a k-epsilon flow: "
        "cfd.turbulence.model = k-epsilon)");

  ++stamp_;
  stats_ = ForceModelStats{};
  stats_.particles = particles.size();
  out.assign(particles.size(), ParticleForce{});
  const double sameTimeTol = 1e-6 * dt;
  const auto registry = optionalForceRegistry();

  for (std::size_t n = 0; n < particles.size(); ++n) {
    const ParticleState& p = particles[n];
    ParticleForce& f = out[n];
    f.id = p.id;
    checkFinite(p.position, p.id, "position", time);
    checkFinite(p.velocity, p.id, "velocity", time);
    checkFinite(p.angularVelocity, p.id, "angular velocity", time);
    checkFinite(p.volume, p.id, "volume", time);
    checkFinite(p.diameter, p.id, "diameter", time);
    if (!(p.volume > 0.0) || !(p.diameter > 0.0))
      throw numericalError(fmt() << "fluid force on particle " << p.id << ": volume " << p.volume
                                 << " m³ and diameter " << p.diameter
                                 << " m must be > 0 at t = " << time << " s");

    const auto stencil = stencilAt(grid, p.position, S.interpolation);
    if (!stencil) {
      f.outsideGrid = true;
      ++stats_.outsideGrid;
      memory_.erase(p.id);
      continue;
    }

    // ---- fluid at the particle
    FluidSample fluid;
    const double rawPorosity = flow.porosity.empty() ? 1.0 : interpolate(*stencil, flow.porosity);
    checkFinite(rawPorosity, p.id, "porosity", time);
    if (rawPorosity < 0.0 || rawPorosity > 1.0 + 1e-9)
      throw numericalError(fmt() << "fluid force on particle " << p.id << ": porosity "
                                 << rawPorosity << " at t = " << time
                                 << " s is outside [0, 1] (invalid porosity field)");
    stats_.minPorositySeen = std::min(stats_.minPorositySeen, rawPorosity);
    if (rawPorosity < S.minPorosity) ++stats_.porosityClamped;
    fluid.porosity = std::clamp(rawPorosity, S.minPorosity, 1.0);
    fluid.velocity = interpolate(*stencil, flow.velocity);
    checkFinite(fluid.velocity, p.id, "fluid velocity", time);
    if (fields.pressureGradient) {
      fluid.pressureGradient = interpolate(*stencil, *fields.pressureGradient);
      checkFinite(fluid.pressureGradient, p.id, "pressure gradient", time);
    }
    if (!fields.vorticity.empty()) {
      fluid.vorticity = interpolate(*stencil, fields.vorticity);
      checkFinite(fluid.vorticity, p.id, "fluid vorticity", time);
    }
    if (!fields.velocityGradient.empty()) {
      fluid.velocityGradient = interpolate(*stencil, fields.velocityGradient);
      if (!fluid.velocityGradient.allFinite())
        notFinite(p.id, "fluid velocity gradient", "a non-finite entry", time);
    }
    if (!fields.acceleration.empty()) {
      fluid.acceleration = interpolate(*stencil, fields.acceleration);
      checkFinite(fluid.acceleration, p.id, "fluid acceleration Du/Dt", time);
    }
    if (!flow.k.empty()) {
      fluid.k = interpolate(*stencil, flow.k);
      checkFinite(fluid.k, p.id, "turbulent kinetic energy k", time);
    }
    if (!flow.epsilon.empty()) {
      fluid.epsilon = interpolate(*stencil, flow.epsilon);
      checkFinite(fluid.epsilon, p.id, "turbulence dissipation rate epsilon", time);
    }

    // ---- per-particle state: decide what "previous" is
    ParticleMemory& mem = memory_[p.id];
    mem.seenStamp = stamp_;
    if (mem.current.valid) {
      if (std::abs(time - mem.current.time) <= sameTimeTol) {
        // repeat of the latest step: keep `previous`
      } else if (time > mem.current.time) {
        mem.previous = mem.current;
      } else if (mem.previous.valid && time > mem.previous.time + sameTimeTol) {
        // the latest step is being redone with a shorter step: keep `previous`
      } else {
        mem = ParticleMemory{};
        mem.seenStamp = stamp_;
        ++stats_.stateResets;
      }
    }
    mem.current.valid = true;
    mem.current.time = time;
    mem.current.velocity = p.velocity;

    // ---- mean drag, pressure gradient, buoyancy
    ForceContext ctx{S,
                     p,
                     fluid,
                     flow.density,
                     flow.viscosity,
                     time,
                     mem.previous,
                     dragLaw_,
                     fluid.velocity - p.velocity};
    f.dragCoefficient = S.dragCorrectionFactor * dragLaw_(fluid.porosity, p.diameter, flow.density,
                                                          flow.viscosity, ctx.relVel.norm());
    f.drag = f.dragCoefficient * ctx.relVel;
    if (fields.pressureGradient)
      f.pressureGradient = pressureGradientForce(p.volume, fluid.pressureGradient);
    if (S.buoyancy) f.buoyancy = buoyancyForce(p.volume, flow.density, flow.gravity);

    // ---- optional contributions, in registry order
    for (const auto& entry : registry)
      if (entry.enabled(S)) entry.apply(ctx, mem, f);

    f.total = f.drag + f.pressureGradient + f.buoyancy + f.lift + f.bedLift + f.addedMass +
              f.history + f.turbulent;
    checkFinite(f.drag, p.id, "drag", time);
    checkFinite(f.dragCoefficient, p.id, "drag coefficient", time);
    checkFinite(f.lift, p.id, "lift", time);
    checkFinite(f.bedLift, p.id, "bed lift", time);
    checkFinite(f.addedMass, p.id, "added mass force", time);
    checkFinite(f.history, p.id, "history force", time);
    checkFinite(f.turbulent, p.id, "turbulent dispersion force", time);
    checkFinite(f.torque, p.id, "torque", time);
    checkFinite(f.total, p.id, "total fluid force", time);
  }

  std::erase_if(memory_, [&](const auto& kv) { return kv.second.seenStamp != stamp_; });
  if (stats_.outsideGrid > 0)
    log_.warning((fmt() << stats_.outsideGrid << " particle(s) outside the fluid grid at t = "
                        << time << " s: fluid force set to zero")
                     .str());
  if (stats_.porosityClamped > 0)
    log_.warning((fmt() << stats_.porosityClamped << " particle(s) at porosity below min_porosity "
                        << S.minPorosity << " at t = " << time << " s (lowest "
                        << stats_.minPorositySeen << "): raised for the force laws")
                     .str());
  if (stats_.stateResets > 0)
    log_.warning((fmt() << stats_.stateResets << " particle(s) saw time go back to " << time
                        << " s: their force history was restarted")
                     .str());
}

void ParticleForceModel::save(std::ostream& os) const {
  std::vector<std::uint64_t> ids;
  ids.reserve(memory_.size());
  for (const auto& kv : memory_) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  os.write(kMagic, sizeof kMagic);
  put(os, static_cast<std::uint64_t>(ids.size()));
  for (const auto id : ids) {
    const ParticleMemory& m = memory_.at(id);
    put(os, id);
    put(os, m.previous);
    put(os, m.current);
    put(os, static_cast<std::uint64_t>(m.history.size()));
    for (const auto& h : m.history) {
      put(os, h.time);
      put(os, h.relVel);
    }
  }
  if (!os) throw ioError("fluid force state: write failed");
}

void ParticleForceModel::restore(std::istream& is) {
  char magic[sizeof kMagic];
  if (!is.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throw ioError("fluid force state: not a fluid-force checkpoint (bad header)");
  std::uint64_t count = 0;
  get(is, count);
  std::unordered_map<std::uint64_t, ParticleMemory> memory;
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint64_t id = 0, samples = 0;
    get(is, id);
    ParticleMemory m;
    get(is, m.previous);
    get(is, m.current);
    get(is, samples);
    if (samples > (std::uint64_t{1} << 32))
      throw ioError(fmt() << "fluid force state: particle " << id << " claims " << samples
                          << " history samples");
    for (std::uint64_t s = 0; s < samples; ++s) {
      HistorySample h;
      get(is, h.time);
      get(is, h.relVel);
      m.history.push_back(h);
    }
    memory.emplace(id, std::move(m));
  }
  memory_ = std::move(memory);
}

}  // namespace armorflow::fluid
