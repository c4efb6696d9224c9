#include "DemService.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>
#include <type_traits>
#include <unordered_map>

#include "armorflow/common/BinaryIo.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Hash.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/dem/PorosityConfig.hpp"
#include "armorflow/dem/RevetmentConfig.hpp"
#include "armorflow/fluid/ForceConfig.hpp"

namespace armorflow::dem_service {
using namespace armorflow::wire;

namespace {
const Logger& log() {
  static const Logger l("dem_service");
  return l;
}

}  // namespace

HelloReply DemService::hello(const Hello&) {
  return {"armorflow-dem", "0.1.0", Role::Dem,
          {"two_way", "frozen_flow", "checkpoint", "output", "porosity"}};
}

// Test hook (docs/checkpoint.md, "Test hooks"): ARMORFLOW_INJECT_NAN=FIELD:INDEX:TIME puts a NaN
// into row INDEX of the array FIELD of the first AdvanceReply that carries the DEM state at or
// after TIME (s), once, so that the whole path of a numerical failure can be tested end to end.
void DemService::readInjection() {
  const char* env = std::getenv("ARMORFLOW_INJECT_NAN");
  if (!env || !*env) return;
  const std::string spec = env;
  const auto a = spec.find(':'), b = spec.rfind(':');
  NanInjection n;
  bool ok = a != std::string::npos && b != a;
  if (ok) {
    n.field = spec.substr(0, a);
    char* end = nullptr;
    const std::string idx = spec.substr(a + 1, b - a - 1), t = spec.substr(b + 1);
    n.index = std::strtoull(idx.c_str(), &end, 10);
    ok = !idx.empty() && *end == '\0';
    n.time = std::strtod(t.c_str(), &end);
    ok = ok && !t.empty() && *end == '\0';
  }
  static const char* fields[] = {"porosity", "solid_velocity", "particle_position", "particle_velocity",
                                 "particle_angular_velocity", "particle_volume", "particle_diameter",
                                 "particle_density"};
  if (ok && std::none_of(std::begin(fields), std::end(fields), [&](const char* f) { return n.field == f; }))
    throw configError("ARMORFLOW_INJECT_NAN='" + spec + "': unknown field '" + n.field +
                      "', expected one of porosity, solid_velocity, particle_position, particle_velocity, "
                      "particle_angular_velocity, particle_volume, particle_diameter, particle_density");
  if (!ok)
    throw configError("ARMORFLOW_INJECT_NAN='" + spec +
                      "': expected FIELD:INDEX:TIME, e.g. particle_velocity:2:0.45");
  log().warning(fmt() << "test hook ARMORFLOW_INJECT_NAN: a NaN goes into " << n.field << "[" << n.index
                      << "] of the first state sent at t >= " << n.time << " s");
  injection_ = n;
}

void DemService::injectNan(ParticleData& p) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::string& f = injection_->field;
  const std::size_t i = injection_->index;
  auto set = [&](auto& v) {
    if (i >= v.size())
      throw configError(fmt() << "ARMORFLOW_INJECT_NAN: index " << i << " is outside '" << f << "' ("
                              << v.size() << " rows)");
    using T = std::decay_t<decltype(v[i])>;
    if constexpr (std::is_same_v<T, Vec3>) v[i].x() = nan;
    else v[i] = nan;
  };
  if (f == "porosity") set(p.porosity);
  else if (f == "solid_velocity") set(p.solidVelocity);
  else if (f == "particle_position") set(p.position);
  else if (f == "particle_velocity") set(p.velocity);
  else if (f == "particle_angular_velocity") set(p.angularVelocity);
  else if (f == "particle_volume") set(p.volume);
  else if (f == "particle_diameter") set(p.diameter);
  else if (f == "particle_density") set(p.density);
  injection_->done = true;
  log().warning(fmt() << "test hook: NaN injected into " << f << "[" << i << "] at t = " << model_->time() << " s");
}

SetupReply DemService::setup(const RunSetup& s) {
  readInjection();
  setup_ = s;
  const auto doc = config::Document::fromString(s.solverConfigYaml, "dem section (from the coupler)");
  const config::Schema schema = dem::demSectionSchema();
  config::validateOrThrow(doc, schema);
  const config::Config cfg(doc, schema);
  dem::DemSettings settings = dem::readDemSettings(cfg);
  settings.gravity = s.gravity;  // the run's gravity is authoritative
  if (settings.scenario == "revetment" && cfg.boolean("revetment.cache"))
    settings.buildCacheFile = dem::revetmentCacheFile(s.solverConfigYaml, s.gravity);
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

void DemService::applyFrozenFlow(double loadFactor) {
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
  for (std::size_t i = 0; i < out.size(); ++i)
    loads_[i] = {out[i].id, loadFactor * out[i].total, loadFactor * out[i].torque};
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
        f.epsilon = a.flow->epsilon;
        frozen_ = std::move(f);
      }
      if (!frozen_) throw peerError("one-way Advance without a flow field (none was sent at the stage start)");
      const double factor = a.loadFactor.value_or(1.0);  // in [0, 1]: the codec checked it
      const long n = substepsTo(a.targetTime);
      applyFrozenFlow(factor);
      model_->advance(n);
      model_->setTime(a.targetTime);
      sendState = a.wantState.value_or(true);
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
      sendState = a.wantState.value_or(true);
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
    if (injection_ && !injection_->done && r.reachedTime >= injection_->time - 1e-12) injectNan(*r.particles);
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

// State of the service (format armorflow-dem-state-3): the DEM model's state (Scene::save), the
// force model's per-particle memory, then what the service itself holds between steps: the
// fluid loads of the last step (reported as fluid_force) and the frozen flow of a one-way stage
// (velocity, pressure, its gradient, porosity, k, and from format 3 on ε). Format 2 (magic
// ...SV2, no ε) and 1 (nothing after the force memory) are still read.
namespace {
constexpr char kServiceMagic2[8] = {'A', 'F', 'D', 'E', 'M', 'S', 'V', '2'};
constexpr char kServiceMagic[8] = {'A', 'F', 'D', 'E', 'M', 'S', 'V', '3'};
using binary::put;
using binary::putDoubles;
template <class T>
T get(std::istream& in) {
  T v{};
  if (!binary::read(in, v)) throw peerError("RestartRequest: the DEM service state is truncated");
  return v;
}
std::vector<double> getDoubles(std::istream& in) {
  std::vector<double> v;
  if (!binary::readDoubles(in, v))
    throw peerError("RestartRequest: the DEM service state is truncated or malformed");
  return v;
}
void putVec3s(std::ostream& o, const std::vector<Vec3>& v) {
  std::vector<double> flat;
  flat.reserve(3 * v.size());
  for (const auto& x : v) flat.insert(flat.end(), {x.x(), x.y(), x.z()});
  putDoubles(o, flat.data(), flat.size());
}
std::vector<Vec3> getVec3s(std::istream& in) {
  const auto flat = getDoubles(in);
  std::vector<Vec3> v;
  v.reserve(flat.size() / 3);
  for (std::size_t i = 0; i + 2 < flat.size(); i += 3) v.emplace_back(flat[i], flat[i + 1], flat[i + 2]);
  return v;
}
}  // namespace

CheckpointReply DemService::checkpoint(const CheckpointRequest& req) {
  if (!model_) throw peerError("CheckpointRequest before RunSetup");
  std::ostringstream os(std::ios::binary);
  model_->save(os);
  forces_->save(os);
  os.write(kServiceMagic, 8);
  put(os, static_cast<std::uint64_t>(loads_.size()));
  for (const auto& l : loads_) {
    put(os, l.id);
    for (int d = 0; d < 3; ++d) put(os, l.force[d]);
    for (int d = 0; d < 3; ++d) put(os, l.torque[d]);
  }
  put(os, static_cast<std::uint8_t>(frozen_ ? 1 : 0));
  if (frozen_) {
    putVec3s(os, frozen_->velocity);
    putDoubles(os, frozen_->pressure.data(), frozen_->pressure.size());
    putVec3s(os, frozen_->pressureGradient);
    putDoubles(os, frozen_->porosity.data(), frozen_->porosity.size());
    putDoubles(os, frozen_->k.data(), frozen_->k.size());
    putDoubles(os, frozen_->epsilon.data(), frozen_->epsilon.size());
  }
  if (!os) throw ioError("DEM service state: write failed");
  const std::string s = os.str();
  return {req.tag, "armorflow-dem-state-3", std::vector<std::uint8_t>(s.begin(), s.end())};
}

void DemService::restart(const RestartRequest& req) {
  if (!model_) throw peerError("RestartRequest before RunSetup");
  std::istringstream is(std::string(req.state.begin(), req.state.end()), std::ios::binary);
  model_->restore(is);
  forces_->restore(is);
  char magic[8] = {};
  is.read(magic, 8);
  if (!is) {  // format armorflow-dem-state-1: the model and the force memory only
    loads_.clear();
    frozen_.reset();
    return;
  }
  const bool withEpsilon = std::memcmp(magic, kServiceMagic, 8) == 0;
  if (!withEpsilon && std::memcmp(magic, kServiceMagic2, 8) != 0)
    throw peerError("RestartRequest '" + req.tag + "': not an ArmorFlow DEM service state (bad magic after the model state)");
  std::vector<dem::ExternalLoad> loads(get<std::uint64_t>(is));
  for (auto& l : loads) {
    l.id = get<std::uint64_t>(is);
    for (int d = 0; d < 3; ++d) l.force[d] = get<double>(is);
    for (int d = 0; d < 3; ++d) l.torque[d] = get<double>(is);
  }
  std::optional<fluid::FlowField> frozen;
  if (get<std::uint8_t>(is) != 0) {
    fluid::FlowField f;
    f.grid = setup_.grid;
    f.density = setup_.fluidDensity;
    f.viscosity = setup_.fluidViscosity;
    f.gravity = setup_.gravity;
    f.velocity = getVec3s(is);
    f.pressure = getDoubles(is);
    f.pressureGradient = getVec3s(is);
    f.porosity = getDoubles(is);
    f.k = getDoubles(is);
    if (withEpsilon) f.epsilon = getDoubles(is);
    frozen = std::move(f);
  }
  // The model's restored bodies already carry these loads; they are kept for the output.
  loads_ = std::move(loads);
  frozen_ = std::move(frozen);
}

}  // namespace armorflow::dem_service
