#include "DemService.hpp"

#include <chrono>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/dem/PorosityConfig.hpp"
#include "armorflow/fluid/ForceConfig.hpp"

namespace armorflow::dem_service {
using namespace armorflow::wire;

namespace {
const Logger& log() {
  static const Logger l("dem_service");
  return l;
}
// The DEM section's schema: the engine's keys plus the porosity keys under "porosity".
config::Schema demSectionSchema() {
  config::Schema s, p;
  dem::declareDemConfig(s);
  dem::declarePorosityConfig(p);
  s.merge(p);  // its keys are "porosity.*"
  return s;
}
}  // namespace

HelloReply DemService::hello(const Hello&) {
  return {"armorflow-dem", "0.1.0", Role::Dem,
          {"two_way", "frozen_flow", "checkpoint", "output", "porosity"}};
}

SetupReply DemService::setup(const RunSetup& s) {
  setup_ = s;
  const auto doc = config::Document::fromString(s.solverConfigYaml, "dem section (from the coupler)");
  const config::Schema schema = demSectionSchema();
  config::validateOrThrow(doc, schema);
  const config::Config cfg(doc, schema);
  dem::DemSettings settings = dem::readDemSettings(cfg);
  settings.gravity = s.gravity;  // the run's gravity is authoritative
  porosity_ = dem::readPorositySettings(cfg);
  model_ = std::make_unique<dem::DemModel>(settings);
  model_->setTime(s.startTime);

  const auto forceDoc = config::Document::fromString(s.forceConfigYaml, "coupling.forces (from the coupler)");
  config::Schema fs;
  fluid::declareForceConfig(fs);
  config::validateOrThrow(forceDoc, fs);
  forces_ = std::make_unique<fluid::ParticleForceModel>(fluid::readForceSettings(config::Config(forceDoc, fs)));

  // Rigid bodies: each ball's share of its body's volume is constant; compute it once.
  const auto& b = model_->balls();
  std::vector<int> body(b.body.begin(), b.body.end());
  dem::PorosityBalls pb;
  pb.centre = b.position;
  pb.radius = b.radius;
  pb.body = body;
  ownedVolume_ = dem::ownedBallVolumes(pb);

  SetupReply r;
  r.stableTimeStep = model_->timeStep() > 0 ? model_->timeStep() : model_->criticalTimeStep();
  r.particleCount = model_->bodyCount();
  r.cellCount = s.grid.cellCount();
  double dmin = 0, rhomin = 0;
  for (const auto& snap : model_->bodies()) {
    if (dmin == 0 || snap.diameter < dmin) dmin = snap.diameter;
    if (rhomin == 0 || snap.density < rhomin) rhomin = snap.density;
  }
  r.minParticleDiameter = dmin;
  r.minParticleDensity = rhomin;
  log().info(fmt() << model_->bodyCount() << " bodies, " << model_->balls().size()
                   << " balls; stable step " << r.stableTimeStep << " s");
  return r;
}

void DemService::timeStep(const TimeStep& t) {
  if (!model_) throw peerError("TimeStep before RunSetup");
  if (!(t.demTimeStep > 0)) throw peerError(fmt() << "agreed DEM time step " << t.demTimeStep << " s is not positive");
  if (t.demTimeStep > model_->criticalTimeStep() * (1.0 + 1e-9) &&
      t.demTimeStep > model_->timeStep() * (1.0 + 1e-9))
    throw peerError(fmt() << "agreed DEM time step " << t.demTimeStep
                          << " s exceeds this DEM's stable step " << model_->criticalTimeStep() << " s");
  model_->setTimeStep(t.demTimeStep);
  couplingInterval_ = t.couplingInterval;
}

long DemService::substepsTo(double target) const {
  const double span = target - model_->time();
  if (span < -1e-12) throw peerError(fmt() << "Advance to t = " << target << " s is before the DEM's time " << model_->time() << " s");
  const double n = span / model_->timeStep();
  const long steps = std::lround(n);
  if (std::fabs(n - static_cast<double>(steps)) > 1e-6 * std::max(1.0, n))
    throw peerError(fmt() << "Advance from t = " << model_->time() << " s to " << target
                          << " s is not a whole number of DEM steps of " << model_->timeStep()
                          << " s (" << n << ")");
  return steps;
}

void DemService::applyForces(const ForceData& f) {
  loads_.resize(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) loads_[i] = {f.id[i], f.total[i], f.torque[i]};
  model_->setExternalLoads(loads_);
}

void DemService::applyFrozenFlow() {
  std::vector<fluid::ParticleState> ps;
  for (const auto& b : model_->bodies()) {
    fluid::ParticleState p;
    p.id = b.id;
    p.position = b.position;
    p.velocity = b.velocity;
    p.angularVelocity = b.angularVelocity;
    p.volume = b.volume;
    p.diameter = b.diameter;
    p.density = b.density;
    ps.push_back(p);
  }
  std::vector<fluid::ParticleForce> out;
  forces_->compute(*frozen_, ps, model_->time(), std::max(couplingInterval_, model_->timeStep()), out);
  loads_.resize(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) loads_[i] = {out[i].id, out[i].total, out[i].torque};
  model_->setExternalLoads(loads_);
}

AdvanceReply DemService::advance(const Advance& a, const Header&) {
  if (!model_) throw peerError("Advance before RunSetup");
  const auto t0 = std::chrono::steady_clock::now();
  AdvanceReply r;
  r.stage = a.stage;
  bool sendState = true;
  switch (a.stage) {
    case Stage::PreFlow:  // held: the particles do not move while the flow develops
      loads_.clear();
      model_->setExternalLoads(loads_);
      model_->setTime(a.targetTime);
      sendState = a.newStage;
      break;
    case Stage::OneWay: {
      if (a.flow) {
        fluid::FlowField f;
        f.grid = setup_.grid;
        f.density = setup_.fluidDensity;
        f.viscosity = setup_.fluidViscosity;
        f.gravity = setup_.gravity;
        f.velocity = a.flow->velocity;
        f.pressure = a.flow->pressure;
        f.pressureGradient = a.flow->pressureGradient;
        f.porosity = a.flow->porosity;
        f.k = a.flow->k;
        frozen_ = std::move(f);
      }
      if (!frozen_) throw peerError("one-way Advance without a flow field (none was sent at the stage start)");
      const long n = substepsTo(a.targetTime);
      applyFrozenFlow();
      model_->advance(n);
      model_->setTime(a.targetTime);
      break;
    }
    case Stage::TwoWay: {
      if (a.forces) applyForces(*a.forces);
      else if (!a.newStage) throw peerError("two-way Advance without particle forces");
      const long n = substepsTo(a.targetTime);
      model_->advance(n);
      model_->setTime(a.targetTime);
      break;
    }
    case Stage::Settle: {
      loads_.clear();  // the flow is stopped: no fluid forces
      model_->setExternalLoads(loads_);
      const long n = substepsTo(a.targetTime);
      model_->advance(n);
      model_->setTime(a.targetTime);
      break;
    }
    default:
      throw peerError("Advance with an unspecified stage");
  }
  r.reachedTime = model_->time();
  r.stableTimeStep = model_->criticalTimeStep();
  r.kineticEnergy = kineticEnergy();
  if (sendState) {
    r.particles = state();
  }
  r.computeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

double DemService::kineticEnergy() const {
  double e = 0;
  for (const auto& b : model_->bodies()) e += 0.5 * b.mass * b.velocity.squaredNorm();
  return e;
}

ParticleData DemService::state() const {
  ParticleData p;
  const auto& b = model_->balls();
  std::vector<int> body(b.body.begin(), b.body.end());
  dem::PorosityBalls pb;
  pb.centre = b.position;
  pb.radius = b.radius;
  pb.body = body;
  pb.ballVelocity = b.velocity;
  pb.ballVolume = ownedVolume_;
  const auto res = dem::computePorosity(setup_.grid, pb, porosity_);
  p.porosity = res.porosity;
  p.solidVelocity = res.solidVelocity;
  for (const auto& s : model_->bodies()) {
    p.id.push_back(s.id);
    p.position.push_back(s.position);
    p.velocity.push_back(s.velocity);
    p.angularVelocity.push_back(s.angularVelocity);
    p.volume.push_back(s.volume);
    p.diameter.push_back(s.diameter);
    p.density.push_back(s.density);
  }
  return p;
}

OutputReply DemService::output(const OutputRequest& req) {
  OutputReply r;
  r.index = req.index;
  const auto bodies = model_->bodies();
  const std::uint64_t n = bodies.size();
  auto vec = [&](const char* name, const char* unit, auto get) {
    NamedArray a{name, unit, "particle", {n, 3}, {}, {}};
    for (const auto& b : bodies) {
      const Vec3 v = get(b);
      a.values.insert(a.values.end(), {v.x(), v.y(), v.z()});
    }
    r.arrays.push_back(std::move(a));
  };
  auto scalar = [&](const char* name, const char* unit, auto get) {
    NamedArray a{name, unit, "particle", {n}, {}, {}};
    for (const auto& b : bodies) a.values.push_back(get(b));
    r.arrays.push_back(std::move(a));
  };
  NamedArray ids{"id", "1", "particle", {n}, {}, {}};
  for (const auto& b : bodies) ids.ids.push_back(b.id);
  r.arrays.push_back(std::move(ids));
  vec("position", "m", [](const dem::BodySnapshot& b) { return b.position; });
  vec("velocity", "m/s", [](const dem::BodySnapshot& b) { return b.velocity; });
  vec("angular_velocity", "rad/s", [](const dem::BodySnapshot& b) { return b.angularVelocity; });
  NamedArray q{"orientation", "1 (quaternion w, x, y, z)", "particle", {n, 4}, {}, {}};
  for (const auto& b : bodies) q.values.insert(q.values.end(), b.orientation.begin(), b.orientation.end());
  r.arrays.push_back(std::move(q));
  scalar("diameter", "m", [](const dem::BodySnapshot& b) { return b.diameter; });
  scalar("volume", "m^3", [](const dem::BodySnapshot& b) { return b.volume; });
  scalar("mass", "kg", [](const dem::BodySnapshot& b) { return b.mass; });
  scalar("density", "kg/m^3", [](const dem::BodySnapshot& b) { return b.density; });
  // The fluid load applied during the last step, per body (zero where none was given).
  {
    NamedArray a{"fluid_force", "N", "particle", {n, 3}, std::vector<double>(3 * n, 0.0), {}};
    std::unordered_map<std::uint64_t, std::size_t> index;
    for (std::size_t i = 0; i < bodies.size(); ++i) index[bodies[i].id] = i;
    for (const auto& l : loads_) {
      auto it = index.find(l.id);
      if (it == index.end()) continue;
      for (int d = 0; d < 3; ++d) a.values[3 * it->second + static_cast<std::size_t>(d)] = l.force[d];
    }
    r.arrays.push_back(std::move(a));
  }
  const auto& balls = model_->balls();
  const std::uint64_t nb = balls.size();
  NamedArray bp{"ball_position", "m", "ball", {nb, 3}, {}, {}};
  NamedArray br{"ball_radius", "m", "ball", {nb}, balls.radius, {}};
  NamedArray bb{"ball_body", "1 (index into the particle arrays)", "ball", {nb}, {}, {}};
  for (std::size_t i = 0; i < nb; ++i) {
    bp.values.insert(bp.values.end(), {balls.position[i].x(), balls.position[i].y(), balls.position[i].z()});
    bb.ids.push_back(balls.body[i]);
  }
  r.arrays.push_back(std::move(bp));
  r.arrays.push_back(std::move(br));
  r.arrays.push_back(std::move(bb));
  const auto st = state();
  r.arrays.push_back({"porosity", "1", "cell", {st.porosity.size()}, st.porosity, {}});
  return r;
}

CheckpointReply DemService::checkpoint(const CheckpointRequest& req) {
  std::ostringstream os(std::ios::binary);
  model_->save(os);
  forces_->save(os);
  const std::string s = os.str();
  return {req.tag, "armorflow-dem-state-1", std::vector<std::uint8_t>(s.begin(), s.end())};
}

void DemService::restart(const RestartRequest& req) {
  if (!model_) throw peerError("RestartRequest before RunSetup");
  std::istringstream is(std::string(req.state.begin(), req.state.end()), std::ios::binary);
  model_->restore(is);
  forces_->restore(is);
}

}  // namespace armorflow::dem_service
