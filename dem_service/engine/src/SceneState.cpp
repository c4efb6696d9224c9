// Scene::save / Scene::restore: the binary state file.
//
// Layout (little-endian host order, checked by a byte-order mark):
//   char[8] "AFDEMST\0", u32 version (=1), u32 0x01020304, u32 sizeof(double)
//   u64 bodies, u64 balls, u64 walls, u64 history entries
//   f64 time, f64 dt, i64 steps, u64 next id
//   per body (fingerprint): u64 id, f64 mass, u32 first ball, u32 ball count
//   per ball (fingerprint): f64 radius, u32 body
//   per body: position[3], velocity[3], orientation w x y z, angular momentum[3],
//             angular velocity[3], external force[3], external torque[3]   (f64)
//   per ball: force[3], torque[3]   (the forces of the last evaluation, used by the next kick)
//   per history entry: u32 ball, u32 partner, u8 wall, shear[3], roll[3]
//
// The Verlet lists are not stored: restore rebuilds them and puts the history back by pair key.
// That continues bit for bit because forces depend only on touching pairs, every touching pair
// is listed after any rebuild, rows are sorted by partner (so sums run in the same order) and a
// pair that is not touching has zero history.
#include <cstring>
#include <istream>
#include <ostream>
#include <string>

#include "armorflow/common/BinaryIo.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/dem/Scene.hpp"

namespace armorflow::dem {
namespace {

constexpr char kMagic[8] = {'A', 'F', 'D', 'E', 'M', 'S', 'T', '\0'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kByteOrder = 0x01020304;

using binary::put;
void putVec(std::ostream& o, const Vec3& v) {
  for (int d = 0; d < 3; ++d) put(o, v[d]);
}

class Reader {
 public:
  explicit Reader(std::istream& in) : in_(in) {}
  template <class T>
  T get() {
    T v{};
    if (!binary::read(in_, v)) throw ioError("DEM state: file is truncated or unreadable");
    return v;
  }
  Vec3 vec() {
    Vec3 v;
    for (int d = 0; d < 3; ++d) v[d] = get<double>();
    return v;
  }

 private:
  std::istream& in_;
};

template <class T>
void expectEqual(const T& stored, const T& actual, const std::string& what) {
  if (std::memcmp(&stored, &actual, sizeof(T)) != 0)
    throw ioError("DEM state: " + what + " differs from the scene (stored " +
                  std::to_string(stored) + ", scene " + std::to_string(actual) +
                  "); restore needs a scene built from the same settings");
}

}  // namespace

void Scene::save(std::ostream& out) const {
  const std::vector<ContactHistory> history = list_.history();
  out.write(kMagic, 8);
  put(out, kVersion);
  put(out, kByteOrder);
  put(out, static_cast<std::uint32_t>(sizeof(double)));
  put(out, static_cast<std::uint64_t>(bodies_.size()));
  put(out, static_cast<std::uint64_t>(balls_.size()));
  put(out, static_cast<std::uint64_t>(walls_.size()));
  put(out, static_cast<std::uint64_t>(history.size()));
  put(out, time_);
  put(out, dt_);
  put(out, static_cast<std::int64_t>(steps_));
  put(out, nextId_);
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    put(out, bodies_.id[b]);
    put(out, bodies_.mass[b]);
    put(out, bodies_.firstBall[b]);
    put(out, bodies_.ballCount[b]);
  }
  for (std::size_t k = 0; k < balls_.size(); ++k) {
    put(out, balls_.radius[k]);
    put(out, balls_.body[k]);
  }
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    putVec(out, bodies_.position[b]);
    putVec(out, bodies_.velocity[b]);
    const Quat& q = bodies_.orientation[b];
    put(out, q.w());
    put(out, q.x());
    put(out, q.y());
    put(out, q.z());
    putVec(out, bodies_.angularMomentum[b]);
    putVec(out, bodies_.angularVelocity[b]);
    putVec(out, bodies_.externalForce[b]);
    putVec(out, bodies_.externalTorque[b]);
  }
  for (std::size_t k = 0; k < balls_.size(); ++k) {
    putVec(out, balls_.force[k]);
    putVec(out, balls_.torque[k]);
  }
  for (const auto& h : history) {
    put(out, h.ball);
    put(out, h.partner);
    put(out, static_cast<std::uint8_t>(h.wall ? 1 : 0));
    putVec(out, h.shear);
    putVec(out, h.roll);
  }
  if (!out) throw ioError("DEM state: write failed");
}

void Scene::restore(std::istream& in) {
  Reader r(in);
  char magic[8];
  in.read(magic, 8);
  if (!in || std::memcmp(magic, kMagic, 8) != 0)
    throw ioError("DEM state: not an ArmorFlow DEM state file (bad magic)");
  const auto version = r.get<std::uint32_t>();
  if (version != kVersion)
    throw ioError("DEM state: version " + std::to_string(version) + ", this build reads version " +
                  std::to_string(kVersion));
  if (r.get<std::uint32_t>() != kByteOrder || r.get<std::uint32_t>() != sizeof(double))
    throw ioError("DEM state: written on a machine with another byte order or double size");
  expectEqual(r.get<std::uint64_t>(), static_cast<std::uint64_t>(bodies_.size()), "body count");
  expectEqual(r.get<std::uint64_t>(), static_cast<std::uint64_t>(balls_.size()), "ball count");
  expectEqual(r.get<std::uint64_t>(), static_cast<std::uint64_t>(walls_.size()), "wall count");
  const auto nHistory = r.get<std::uint64_t>();
  const auto time = r.get<double>();
  const auto dt = r.get<double>();
  const auto steps = r.get<std::int64_t>();
  const auto nextId = r.get<std::uint64_t>();
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    const std::string at = "body " + std::to_string(b);
    expectEqual(r.get<std::uint64_t>(), bodies_.id[b], at + " id");
    expectEqual(r.get<double>(), bodies_.mass[b], at + " mass");
    expectEqual(r.get<std::uint32_t>(), bodies_.firstBall[b], at + " first ball");
    expectEqual(r.get<std::uint32_t>(), bodies_.ballCount[b], at + " ball count");
  }
  for (std::size_t k = 0; k < balls_.size(); ++k) {
    expectEqual(r.get<double>(), balls_.radius[k], "ball " + std::to_string(k) + " radius");
    expectEqual(r.get<std::uint32_t>(), balls_.body[k], "ball " + std::to_string(k) + " body");
  }
  BodyArrays next = bodies_;
  for (std::size_t b = 0; b < next.size(); ++b) {
    next.position[b] = r.vec();
    next.velocity[b] = r.vec();
    const double w = r.get<double>(), x = r.get<double>(), y = r.get<double>(), z = r.get<double>();
    next.orientation[b] = Quat(w, x, y, z);
    next.angularMomentum[b] = r.vec();
    next.angularVelocity[b] = r.vec();
    next.externalForce[b] = r.vec();
    next.externalTorque[b] = r.vec();
  }
  std::vector<Vec3> force(balls_.size()), torque(balls_.size());
  for (std::size_t k = 0; k < balls_.size(); ++k) {
    force[k] = r.vec();
    torque[k] = r.vec();
  }
  std::vector<ContactHistory> history(nHistory);
  for (auto& h : history) {
    h.ball = r.get<std::uint32_t>();
    h.partner = r.get<std::uint32_t>();
    h.wall = r.get<std::uint8_t>() != 0;
    h.shear = r.vec();
    h.roll = r.vec();
  }
  // Everything read: commit.
  bodies_ = std::move(next);
  time_ = time;
  dt_ = dt;
  steps_ = steps;
  nextId_ = nextId;
  for (std::size_t b = 0; b < bodies_.size(); ++b) Integrator::updateBalls(bodies_, balls_, b);
  balls_.force = std::move(force);
  balls_.torque = std::move(torque);
  VerletList fresh(list_.skin());  // no history carried from the scene's previous run
  fresh.setThreads(threads_);
  list_ = std::move(fresh);
  list_.build(balls_, walls_);
  list_.setHistory(history);
  forcesValid_ = true;
}

}  // namespace armorflow::dem
