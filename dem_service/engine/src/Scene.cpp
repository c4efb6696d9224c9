#include "armorflow/dem/Scene.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/LinearContactModel.hpp"
#include "armorflow/dem/TimeStep.hpp"

namespace armorflow::dem {

Scene::Scene()
    : contact_(
          std::make_unique<LinearContactModel>(ContactParams{}, ContactParams{}, false, true)) {
  list_.setSkin(0.002);
}

Scene::~Scene() = default;

std::size_t Scene::addBody(const RigidShape& shape, const Vec3& position, const Quat& orientation,
                           const Vec3& velocity, const Vec3& angularVelocity,
                           std::optional<std::uint64_t> id) {
  const std::uint64_t bodyId = id.value_or(nextId_);
  if (index_.count(bodyId))
    throw configError("DEM: body id " + std::to_string(bodyId) + " is already in use");
  if (!position.allFinite() || !velocity.allFinite() || !angularVelocity.allFinite())
    throw configError("DEM: body " + std::to_string(bodyId) +
                      ": position, velocity and angular velocity must be finite");
  const Quat rot = orientation.normalized();
  const Quat q = (rot * shape.principalToDefinition()).normalized();
  const std::size_t b = bodies_.size();
  const double m = shape.mass();
  const Vec3 inertia = shape.principalInertia();
  bodies_.id.push_back(bodyId);
  bodies_.position.push_back(position + rot * shape.centroidInDefinition());
  bodies_.velocity.push_back(velocity);
  bodies_.orientation.push_back(q);
  bodies_.angularMomentum.push_back(q * inertia.cwiseProduct(q.conjugate() * angularVelocity));
  bodies_.angularVelocity.push_back(angularVelocity);
  bodies_.mass.push_back(m);
  bodies_.invMass.push_back(1.0 / m);
  bodies_.inertia.push_back(inertia);
  bodies_.invInertia.push_back(inertia.cwiseInverse());
  bodies_.volume.push_back(shape.volume());
  bodies_.density.push_back(shape.density());
  bodies_.firstBall.push_back(static_cast<std::uint32_t>(balls_.size()));
  bodies_.ballCount.push_back(static_cast<std::uint32_t>(shape.balls().size()));
  bodies_.spherical.push_back(shape.isSingleSphere() ? 1 : 0);
  bodies_.externalForce.push_back(Vec3::Zero());
  bodies_.externalTorque.push_back(Vec3::Zero());
  for (const auto& ball : shape.balls())
    balls_.append(static_cast<std::uint32_t>(b), ball.centre, ball.radius, m);
  // A sphere's angular momentum must be exactly I ω for the fast path (I isotropic).
  if (shape.isSingleSphere()) bodies_.angularMomentum[b] = inertia.x() * angularVelocity;
  Integrator::updateBalls(bodies_, balls_, b);
  index_.emplace(bodyId, b);
  nextId_ = std::max(nextId_, bodyId + 1);
  list_.invalidate();
  forcesValid_ = false;
  return b;
}

std::size_t Scene::addSphere(const Vec3& centre, double radius, double density,
                             const Vec3& velocity, std::optional<std::uint64_t> id) {
  return addBody(RigidShape::sphere(radius, density), centre, Quat::Identity(), velocity,
                 Vec3::Zero(), id);
}

std::size_t Scene::addPlane(const Vec3& point, const Vec3& normal) {
  const std::size_t w = walls_.addPlane(point, normal);
  list_.invalidate();
  forcesValid_ = false;
  return w;
}

std::size_t Scene::addPolygon(const std::vector<Vec3>& vertices) {
  const std::size_t w = walls_.addPolygon(PolygonWall(vertices));
  list_.invalidate();
  forcesValid_ = false;
  return w;
}

void Scene::setContactModel(std::unique_ptr<ContactModel> model) {
  if (!model) throw configError("DEM: contact model must not be null");
  contact_ = std::move(model);
  forcesValid_ = false;
}

const ContactModel& Scene::contactModel() const { return *contact_; }

void Scene::setSkin(double skin) {
  if (!(skin > 0.0) || !std::isfinite(skin))
    throw configError("dem.skin = " + std::to_string(skin) + ": expected a positive length (m)");
  list_.setSkin(skin);
}

void Scene::setThreads(int threads) {
  if (threads < 1)
    throw configError("dem.threads = " + std::to_string(threads) + ": expected at least 1");
  threads_ = threads;
  list_.setThreads(threads);
  integrator_.setThreads(threads);
}

void Scene::setTimeStep(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw configError("dem.time_step = " + std::to_string(dt) + ": expected a positive time (s)");
  dt_ = dt;
}

void Scene::setExternalLoad(std::size_t b, const Vec3& force, const Vec3& torque) {
  if (!force.allFinite() || !torque.allFinite())
    throw numericalError("DEM: external load on body " + std::to_string(bodies_.id.at(b)) +
                         " is not finite at t = " + std::to_string(time_) + " s");
  bodies_.externalForce.at(b) = force;
  bodies_.externalTorque[b] = torque;
}

std::optional<std::size_t> Scene::findBody(std::uint64_t id) const {
  const auto it = index_.find(id);
  if (it == index_.end()) return std::nullopt;
  return it->second;
}

double Scene::criticalTimeStep() const {
  return dem::criticalTimeStep(bodies_, balls_, contact_->stoneParams(), contact_->wallParams());
}

void Scene::computeForces() {
  if (list_.needsRebuild(balls_)) list_.build(balls_, walls_);
  report_ = contact_->computeForces(balls_, walls_, list_, dt_, threads_);
  if (report_.ratio > maxOverlapRatio_) throwOverlap();
}

void Scene::prepareForces() {
  for (std::size_t b = 0; b < bodies_.size(); ++b) Integrator::updateBalls(bodies_, balls_, b);
  list_.invalidate();
  computeForces();
  forcesValid_ = true;
}

void Scene::advance(long nSteps) {
  if (nSteps <= 0) return;
  if (!(dt_ > 0.0)) throw configError("DEM: the time step is not set (dem.time_step)");
  if (!forcesValid_) prepareForces();
  for (long s = 0; s < nSteps; ++s) {
    if (const auto bad = integrator_.kickDrift(bodies_, balls_, dt_, s == 0 ? 1 : 2))
      throwNonFinite(*bad, time_ + dt_);  // found in the drift of the step ending then
    time_ += dt_;
    ++steps_;
    computeForces();
  }
  if (const auto bad = integrator_.kick(bodies_, balls_, dt_)) throwNonFinite(*bad, time_);
}

void Scene::throwNonFinite(std::size_t b, double t) const {
  const char* what = !bodies_.position[b].allFinite()   ? "position"
                     : !bodies_.velocity[b].allFinite() ? "velocity"
                                                        : "angular momentum";
  std::ostringstream m;
  m << "DEM: body id " << bodies_.id[b] << ": " << what << " is NaN/Inf at t = " << t
    << " s (time step " << dt_ << " s, critical " << criticalTimeStep() << " s before safety)";
  throw numericalError(m.str());
}

void Scene::throwOverlap() const {
  const OverlapReport& r = report_;
  std::ostringstream m;
  m << "DEM: unstable step at t = " << time_ << " s: overlap of body id "
    << bodies_.id[balls_.body[r.ball]] << " (ball " << r.ball << ") with ";
  if (r.wall)
    m << "wall " << r.partner;
  else
    m << "body id " << bodies_.id[balls_.body[r.partner]] << " (ball " << r.partner << ")";
  m << " is " << r.ratio << " of the radius, above the limit " << maxOverlapRatio_ << " (time step "
    << dt_ << " s, critical " << criticalTimeStep() << " s before safety)";
  throw numericalError(m.str());
}

}  // namespace armorflow::dem
