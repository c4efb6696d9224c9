#pragma once
// The DEM engine: bodies, their balls, walls, the contact model, the neighbour lists and the
// integrator, advanced together. Bodies are added from a RigidShape (sphere or clump) and never
// removed or reordered. Forces, the Verlet lists and the integrator's half-step state are internal;
// advance() keeps them consistent.
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "armorflow/dem/BallArrays.hpp"
#include "armorflow/dem/BodyArrays.hpp"
#include "armorflow/dem/ContactModel.hpp"
#include "armorflow/dem/Integrator.hpp"
#include "armorflow/dem/RigidShape.hpp"
#include "armorflow/dem/VerletList.hpp"
#include "armorflow/dem/WallSet.hpp"

namespace armorflow::dem {

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // ---- building ----
  // Places `shape` with its definition frame at `position` (m) rotated by `orientation`; velocity
  // is that of the centre of mass (m/s), angularVelocity in the world frame (rad/s). Returns the
  // body index; the id is `id` or the next free one.
  std::size_t addBody(const RigidShape& shape, const Vec3& position,
                      const Quat& orientation = Quat::Identity(),
                      const Vec3& velocity = Vec3::Zero(),
                      const Vec3& angularVelocity = Vec3::Zero(),
                      std::optional<std::uint64_t> id = std::nullopt);
  std::size_t addSphere(const Vec3& centre, double radius, double density,
                        const Vec3& velocity = Vec3::Zero(),
                        std::optional<std::uint64_t> id = std::nullopt);
  std::size_t addPlane(const Vec3& point, const Vec3& normal);
  std::size_t addPolygon(const std::vector<Vec3>& vertices);
  void setContactModel(std::unique_ptr<ContactModel> model);

  // ---- parameters ----
  void setGravity(const Vec3& g) { integrator_.setGravity(g); }  // m/s²
  const Vec3& gravity() const { return integrator_.gravity(); }
  // Cundall's local damping α (Integrator.hpp), for quasi-static settling; 0 = none (default).
  void setLocalDamping(double alpha) { integrator_.setLocalDamping(alpha); }
  double localDamping() const { return integrator_.localDamping(); }
  void setSkin(double skin);  // m, Verlet skin
  double skin() const { return list_.skin(); }
  void setThreads(int threads);  // OpenMP threads (results do not depend on it)
  int threads() const { return threads_; }
  void setMaxOverlapRatio(double ratio) { maxOverlapRatio_ = ratio; }  // overlap / radius limit
  double maxOverlapRatio() const { return maxOverlapRatio_; }
  void setTimeStep(double dt);  // s
  double timeStep() const { return dt_; }
  double time() const { return time_; }  // s, simulated
  void setTime(double t) { time_ = t; }
  // External force (N) and torque about the COM (N·m) of body index b, held until changed.
  void setExternalLoad(std::size_t b, const Vec3& force, const Vec3& torque);

  // ---- running ----
  // Advances nSteps steps of timeStep(). Throws armorflow::Error(ExitCode::Numerical) naming body,
  // quantity and time on NaN/Inf or on an overlap above maxOverlapRatio (an unstable step).
  void advance(long nSteps);
  // Δt_crit without safety factor (TimeStep.hpp); +inf for an empty scene.
  double criticalTimeStep() const;
  long stepCount() const { return steps_; }

  // ---- access ----
  const BallArrays& balls() const { return balls_; }
  const BodyArrays& bodies() const { return bodies_; }
  const WallSet& walls() const { return walls_; }
  const ContactModel& contactModel() const;
  const VerletList& neighbors() const { return list_; }
  std::optional<std::size_t> findBody(std::uint64_t id) const;
  // Contacts and worst overlap of the last force evaluation.
  const OverlapReport& lastContacts() const { return report_; }

  // ---- state (SceneState.cpp) ----
  // Binary, versioned; restore() needs a scene built the same way (same bodies, balls, walls) and
  // continues bit for bit.
  void save(std::ostream& out) const;
  void restore(std::istream& in);

 private:
  void prepareForces();
  void computeForces();
  [[noreturn]] void throwNonFinite(std::size_t body, double t) const;
  [[noreturn]] void throwOverlap() const;

  BallArrays balls_;
  BodyArrays bodies_;
  WallSet walls_;
  VerletList list_;
  Integrator integrator_;
  std::unique_ptr<ContactModel> contact_;
  std::unordered_map<std::uint64_t, std::size_t> index_;
  std::uint64_t nextId_ = 0;
  OverlapReport report_;
  double dt_ = 0.0;
  double time_ = 0.0;
  long steps_ = 0;
  int threads_ = 1;
  double maxOverlapRatio_ = 0.25;
  bool forcesValid_ = false;
};

}  // namespace armorflow::dem
