#include "armorflow/dem/DemModel.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/dem/ScenarioRegistry.hpp"

namespace armorflow::dem {

DemModel::DemModel(const DemSettings& settings)
    : settings_(settings), scene_(std::make_unique<Scene>()) {
  validateDemSettings(settings_);
  Scene& s = *scene_;
  s.setContactModel(makeContactModel(settings_.contactModel, settings_.stone, settings_.wall,
                                     settings_.rollingResistance));
  s.setGravity(settings_.gravity);
  s.setSkin(settings_.skin);
  s.setThreads(settings_.threads);
  s.setMaxOverlapRatio(settings_.maxOverlapRatio);
  buildScenario(s, settings_);
  if (settings_.timeStep > 0.0) {
    s.setTimeStep(settings_.timeStep);
  } else {
    const double dt = criticalTimeStep();
    if (!std::isfinite(dt))
      throw configError(
          "dem.time_step = 0 (automatic) but the scene has no bodies to derive it "
          "from; give dem.time_step in s");
    s.setTimeStep(dt);
  }
}

DemModel::~DemModel() = default;

double DemModel::criticalTimeStep() const {
  return settings_.safetyFactor * scene_->criticalTimeStep();
}
void DemModel::setTimeStep(double dt) { scene_->setTimeStep(dt); }
double DemModel::timeStep() const { return scene_->timeStep(); }
double DemModel::time() const { return scene_->time(); }
void DemModel::setTime(double t) { scene_->setTime(t); }
void DemModel::advance(long nSteps) { scene_->advance(nSteps); }
std::size_t DemModel::bodyCount() const { return scene_->bodies().size(); }

std::vector<BodySnapshot> DemModel::bodies() const {
  const BodyArrays& b = scene_->bodies();
  std::vector<BodySnapshot> out(b.size());
  for (std::size_t i = 0; i < b.size(); ++i) {
    BodySnapshot& s = out[i];
    s.id = b.id[i];
    s.position = b.position[i];
    s.velocity = b.velocity[i];
    s.angularVelocity = b.angularVelocity[i];
    const Quat& q = b.orientation[i];
    s.orientation = {q.w(), q.x(), q.y(), q.z()};
    s.volume = b.volume[i];
    s.diameter = std::cbrt(6.0 * b.volume[i] / std::numbers::pi);
    s.mass = b.mass[i];
    s.density = b.density[i];
  }
  return out;
}

void DemModel::setExternalLoads(const std::vector<ExternalLoad>& loads) {
  Scene& s = *scene_;
  // Check everything first so that a bad message leaves the loads untouched.
  std::vector<std::size_t> index(loads.size());
  for (std::size_t k = 0; k < loads.size(); ++k) {
    const auto b = s.findBody(loads[k].id);
    if (!b)
      throw peerError("DEM: external load for unknown body id " + std::to_string(loads[k].id) +
                      " (the scene has " + std::to_string(bodyCount()) + " bodies)");
    if (!loads[k].force.allFinite() || !loads[k].torque.allFinite()) {
      std::ostringstream m;
      m << "DEM: external load on body id " << loads[k].id << " is not finite (force "
        << loads[k].force.transpose() << " N, torque " << loads[k].torque.transpose()
        << " N·m) at t = " << s.time() << " s";
      throw numericalError(m.str());
    }
    index[k] = *b;
  }
  for (std::size_t b = 0; b < bodyCount(); ++b) s.setExternalLoad(b, Vec3::Zero(), Vec3::Zero());
  for (std::size_t k = 0; k < loads.size(); ++k)
    s.setExternalLoad(index[k], loads[k].force, loads[k].torque);
}

void DemModel::save(std::ostream& out) const { scene_->save(out); }
void DemModel::restore(std::istream& in) { scene_->restore(in); }

}  // namespace armorflow::dem
