#include "CfdService.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "armorflow/cfd/CfdConfig.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/fluid/ForceConfig.hpp"
#include "armorflow/fluid/MomentumExchange.hpp"

namespace armorflow::cfd_service {
using namespace armorflow::wire;

namespace {
const Logger& log() {
  static const Logger l("cfd_service");
  return l;
}
}  // namespace

HelloReply CfdService::hello(const Hello&) {
  return {"armorflow-cfd",
          "0.1.0",
          Role::Cfd,
          {"two_way", "frozen_flow", "checkpoint", "output", "probes"}};
}

SetupReply CfdService::setup(const RunSetup& s) {
  setup_ = s;
  const auto doc =
      config::Document::fromString(s.solverConfigYaml, "cfd section (from the coupler)");
  config::Schema schema;
  cfd::declareCfdConfig(schema);
  config::validateOrThrow(doc, schema);
  cfd::CfdSettings settings = cfd::readCfdSettings(config::Config(doc, schema));
  // The run-level fluid and gravity are authoritative.
  settings.density = s.fluidDensity;
  settings.viscosity = s.fluidViscosity;
  settings.gravity = s.gravity;
  solver_ = std::make_unique<cfd::FlowSolver>(settings, s.grid);
  solver_->setProbeHistoryEnabled(false);  // probes go to the coupler every step (soak: no growth)
  solver_->setTime(s.startTime);
  blocked_ = solver_->solidMask();

  const auto forceDoc =
      config::Document::fromString(s.forceConfigYaml, "coupling.forces (from the coupler)");
  config::Schema fs;
  fluid::declareForceConfig(fs);
  config::validateOrThrow(forceDoc, fs);
  forces_ = std::make_unique<fluid::ParticleForceModel>(
      fluid::readForceSettings(config::Config(forceDoc, fs)));
  if (fluid::usesTurbulentAdmittance(forces_->settings()) && !solver_->hasTurbulentDissipation())
    throw configError(
        "key 'coupling.forces.turbulent_dispersion.admittance' = 'vickery' needs the "
        "dissipation rate of k-epsilon turbulence, but cfd.turbulence.model is '" +
        settings.turbulenceModel + "' (expected k-epsilon, or admittance: none)");

  SetupReply r;
  solver_->setInletVelocity(s.maxInletVelocity);  // the stable step at the fastest flow step
  r.stableTimeStep = solver_->stableTimeStep();
  fastestFlowStep_ = r.stableTimeStep;
  solver_->setInletVelocity(0.0);
  r.cellCount = s.grid.cellCount();
  for (const auto& p : solver_->sampleProbes()) {
    r.probeNames.push_back(p.name);
    r.probePositions.push_back(p.position);
  }
  log().info(fmt() << s.grid.cellCount() << " cells; stable step " << r.stableTimeStep << " s at "
                   << s.maxInletVelocity << " m/s");
  return r;
}

void CfdService::timeStep(const TimeStep& t) {
  if (!solver_) throw peerError("TimeStep before RunSetup");
  if (!(t.cfdTimeStep > 0))
    throw peerError(fmt() << "agreed CFD time step " << t.cfdTimeStep << " s is not positive");
  interval_ = t.cfdTimeStep;
}

fluid::FlowField CfdService::flowField() const {
  fluid::FlowField f;
  f.grid = setup_.grid;
  f.density = setup_.fluidDensity;
  f.viscosity = setup_.fluidViscosity;
  f.gravity = setup_.gravity;
  f.velocity = solver_->velocity();
  f.pressure = solver_->pressure();
  f.pressureGradient = solver_->pressureGradient();
  f.porosity = solver_->porosity();
  f.k = solver_->turbulentKineticEnergy();
  // ε only where a force law uses it (the admittance): not copied every coupling step otherwise.
  if (fluid::usesTurbulentAdmittance(forces_->settings()) && solver_->hasTurbulentDissipation())
    f.epsilon = solver_->turbulentDissipation();
  // Solid (blocked) cells have porosity 0 in the solver; particles there see the clamped value.
  return f;
}

ForceData CfdService::couple(const ParticleData& p, double dt) {
  std::vector<fluid::ParticleState> ps(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    ps[i] = {p.id[i],     p.position[i], p.velocity[i], p.angularVelocity[i],
             p.volume[i], p.diameter[i], p.density[i]};
  std::vector<fluid::ParticleForce> out;
  const fluid::FlowField field = flowField();
  forces_->compute(field, ps, solver_->time(), dt, out);
  const auto method = forces_->settings().interpolation;
  solver_->setParticleMomentumSource(
      fluid::momentumSourceOnGrid(setup_.grid, ps, out, method, blocked_),
      forces_->settings().semiImplicitDrag
          ? fluid::dragCoefficientOnGrid(setup_.grid, ps, out, method, blocked_)
          : std::vector<double>{});
  solver_->setParticleDiameter(fluid::sauterDiameterOnGrid(setup_.grid, ps));
  ForceData f;
  f.id = p.id;
  for (const auto& x : out) {
    f.total.push_back(x.total);
    f.drag.push_back(x.drag);
    f.pressureGradient.push_back(x.pressureGradient);
    f.buoyancy.push_back(x.buoyancy);
    f.extension.push_back(x.lift + x.bedLift + x.addedMass + x.history + x.turbulent);
    f.torque.push_back(x.torque);
  }
  return f;
}

ProbeData CfdService::probes() const {
  ProbeData p;
  const bool withK = solver_->hasTurbulentKineticEnergy();
  for (const auto& s : solver_->sampleProbes()) {
    p.velocity.push_back(s.velocity);
    p.pressure.push_back(s.pressure);
    if (withK) p.k.push_back(s.k);
  }
  return p;
}

// Advances the flow to `target` in sub-steps no longer than the solver's stable step, taken
// anew before each sub-step (the flow may speed up within one Advance: the pre-flow's requests
// span several stable steps, and a new flow step raises the inlet at once). `beforeSubStep(h)`
// runs before each sub-step of length h (the pre-flow's held-bed drag).
void CfdService::step(double target, AdvanceReply& r, bool reportSubSteps,
                      const std::function<void(double)>& beforeSubStep) {
  const double span = target - solver_->time();
  if (span < -1e-12)
    throw peerError(fmt() << "Advance to t = " << target << " s is before the CFD's time "
                          << solver_->time() << " s");
  if (span <= 0) return;
  // Never longer than the stable step at the fastest flow step either, as the coupler's own
  // pre-flow step (docs/coupler.md): the flow speeds up within the span.
  const auto stableNow = [this] {
    double s = solver_->stableTimeStep();
    if (fastestFlowStep_ > 0) s = std::min(s, fastestFlowStep_);
    if (!(s > 0) || !std::isfinite(s))
      throw numericalError(fmt() << "CFD numerical failure: stable time step " << s
                                 << " s at t = " << solver_->time() << " s");
    return s;
  };
  const double stable = stableNow();
  const long n = std::max(1L, static_cast<long>(std::ceil(span / stable - 1e-9)));
  if (reportSubSteps && n > mostSubSteps_) {  // what slows the CFD, said once per new largest count
    mostSubSteps_ = n;
    const auto lim = solver_->stableTimeStepLimit();
    fmt m;
    m << "t = " << solver_->time() << " s: " << n << " sub-steps per coupling step of " << span
      << " s (the most so far): stable step " << lim.dt << " s, set by the " << lim.by << " limit";
    if (lim.cell[0] >= 0) {
      const Vec3 c = setup_.grid.cellCentre(lim.cell[0], lim.cell[1], lim.cell[2]);
      m << " at cell (" << lim.cell[0] << ", " << lim.cell[1] << ", " << lim.cell[2]
        << "), centre (" << c.x() << ", " << c.y() << ", " << c.z() << ") m, "
        << (lim.by == "viscous" ? "nu_eff " : "sum |u|/h ") << lim.value
        << (lim.by == "viscous" ? " m^2/s" : " 1/s");
    }
    log().info(m);
  }
  const double end = 1e-12 * std::max(1.0, std::fabs(target));
  long k = n;  // sub-steps left
  for (double remaining = span; remaining > end;) {
    const double h = remaining / static_cast<double>(k);
    if (beforeSubStep) beforeSubStep(h);
    const auto rep = solver_->advance(h);
    r.iterations += static_cast<std::uint32_t>(rep.outerIterations);
    r.residual = rep.continuityResidual;
    r.momentumResidual = rep.momentumResidual;
    // The rest of the span in sub-steps of at most the stable step now.
    remaining = target - solver_->time();
    if (remaining > end)
      k = std::max(1L, static_cast<long>(std::ceil(remaining / stableNow() - 1e-9)));
  }
  solver_->setTime(target);
}

AdvanceReply CfdService::advance(const Advance& a, const Header&) {
  if (!solver_) throw peerError("Advance before RunSetup");
  const auto t0 = std::chrono::steady_clock::now();
  const long clampedBefore = solver_->clampedPorosityCount();
  AdvanceReply r;
  r.stage = a.stage;
  switch (a.stage) {
    case Stage::PreFlow:
      if (a.particles) {  // at the stage start (and after a restart): the bed as it is held
        // Held: the bed does not move, so it displaces no fluid (solid velocity zero).
        solver_->setPorosity(a.particles->porosity,
                             std::vector<Vec3>(a.particles->solidVelocity.size(), Vec3::Zero()));
        held_ = *a.particles;
        for (auto& v : held_->velocity) v.setZero();
        for (auto& w : held_->angularVelocity) w.setZero();
      }
      solver_->setInletVelocity(a.inletVelocity);
      if (forces_->settings().heldBedDrag && held_ && held_->size() > 0) {
        // The held bed's drag on the flow of each sub-step, as when each was its own request.
        step(a.targetTime, r, false, [this](double h) { (void)couple(*held_, h); });
      } else {
        solver_->setParticleMomentumSource(
            std::vector<Vec3>(setup_.grid.cellCount(), Vec3::Zero()));
        step(a.targetTime, r, false);
      }
      break;
    case Stage::OneWay:  // held: the developed flow is frozen and imposed on the DEM
      held_.reset();
      if (a.newStage) {
        const auto f = flowField();
        r.flow =
            FlowFieldData{f.velocity, f.pressure, f.pressureGradient, f.porosity, f.k, f.epsilon};
      }
      solver_->setTime(a.targetTime);
      break;
    case Stage::TwoWay: {
      if (!a.particles) throw peerError("two-way Advance without porosity and particle states");
      solver_->setInletVelocity(a.inletVelocity);
      solver_->setPorosity(a.particles->porosity, a.particles->solidVelocity);
      r.forces = couple(*a.particles, a.targetTime - solver_->time());
      step(a.targetTime, r);
      break;
    }
    case Stage::Settle:  // flow stopped, flume drained: the field is kept for the next step
      solver_->setTime(a.targetTime);
      break;
    default:
      throw peerError("Advance with an unspecified stage");
  }
  r.reachedTime = solver_->time();
  r.stableTimeStep = solver_->stableTimeStep();
  double umax = 0;
  for (const auto& v : solver_->velocity()) umax = std::max(umax, v.norm());
  r.maxVelocity = umax;
  r.warnings = static_cast<std::uint64_t>(solver_->clampedPorosityCount() - clampedBefore);
  r.probes = probes();
  r.computeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

OutputReply CfdService::output(const OutputRequest& req) {
  OutputReply r;
  r.index = req.index;
  const std::uint64_t n = setup_.grid.cellCount();
  auto vec = [&](const char* name, const char* unit, const std::vector<Vec3>& v) {
    NamedArray a{name, unit, "cell", {n, 3}, {}, {}};
    a.values.reserve(3 * n);
    for (const auto& x : v) a.values.insert(a.values.end(), {x.x(), x.y(), x.z()});
    r.arrays.push_back(std::move(a));
  };
  vec("velocity", "m/s", solver_->velocity());
  vec("pressure_gradient", "Pa/m", solver_->pressureGradient());
  r.arrays.push_back(
      {"pressure", "Pa (dynamic, p - rho g.x)", "cell", {n}, solver_->pressure(), {}});
  r.arrays.push_back({"porosity", "1", "cell", {n}, solver_->porosity(), {}});
  r.arrays.push_back({"k", "m^2/s^2", "cell", {n}, solver_->turbulentKineticEnergy(), {}});
  if (solver_->hasTurbulentDissipation())
    r.arrays.push_back({"epsilon", "m^2/s^3", "cell", {n}, solver_->turbulentDissipation(), {}});
  std::vector<double> mask;
  for (auto m : solver_->solidMask()) mask.push_back(m);
  r.arrays.push_back({"solid", "1 (1 = blocked cell)", "cell", {n}, mask, {}});
  return r;
}

CheckpointReply CfdService::checkpoint(const CheckpointRequest& req) {
  std::ostringstream os(std::ios::binary);
  solver_->save(os);
  forces_->save(os);
  const std::string s = os.str();
  return {req.tag, "armorflow-cfd-state-1", std::vector<std::uint8_t>(s.begin(), s.end())};
}

void CfdService::restart(const RestartRequest& req) {
  if (!solver_) throw peerError("RestartRequest before RunSetup");
  std::istringstream is(std::string(req.state.begin(), req.state.end()), std::ios::binary);
  solver_->restore(is);
  forces_->restore(is);
}

}  // namespace armorflow::cfd_service
