#include "armorflow/dem/TiltTest.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/Scene.hpp"

namespace armorflow::dem {

namespace {

std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

void checkSchedule(const TiltSchedule& t, const Vec3& g) {
  const auto bad = [](const std::string& field, const std::string& value, const std::string& want) {
    return configError("tilt test: " + field + " = " + value + ", expected " + want);
  };
  if (!t.axis.allFinite() || std::abs(t.axis.norm() - 1.0) > 1e-9)
    throw bad("axis", "(" + num(t.axis.x()) + ", " + num(t.axis.y()) + ", " + num(t.axis.z()) + ")",
              "a unit vector");
  if (g.norm() == 0.0) throw bad("the scene's gravity", "0", "a non-zero gravity to turn");
  if (std::abs(t.axis.dot(g.normalized())) > 1e-9)
    throw bad("axis", "not perpendicular to gravity",
              "an axis perpendicular to the scene's gravity");
  if (!(t.increment > 0.0)) throw bad("increment", num(t.increment), "> 0 deg");
  if (!(t.start >= 0.0)) throw bad("start", num(t.start), ">= 0 deg");
  if (!(t.maxTilt >= t.start) || !(t.maxTilt < 90.0))
    throw bad("maxTilt", num(t.maxTilt), "start (" + num(t.start) + ") … < 90 deg");
  if (!(t.hold > 0.0)) throw bad("hold", num(t.hold), "> 0 s");
  if (t.thresholds.empty()) throw bad("thresholds", "none", "at least one displacement threshold");
  for (std::size_t k = 0; k < t.thresholds.size(); ++k)
    if (!(t.thresholds[k] > 0.0) || (k > 0 && !(t.thresholds[k] > t.thresholds[k - 1])))
      throw bad("thresholds[" + std::to_string(k) + "]", num(t.thresholds[k]),
                "> 0 m and increasing");
  if (!(t.stopFraction >= 0.0 && t.stopFraction <= 1.0))
    throw bad("stopFraction", num(t.stopFraction), "in [0, 1]");
}

}  // namespace

std::vector<TiltRow> runTiltTest(Scene& scene, std::span<const std::size_t> watched,
                                 const TiltSchedule& t,
                                 const std::function<void(const TiltRow&)>& onRow) {
  const Vec3 g0 = scene.gravity();
  checkSchedule(t, g0);
  if (!(scene.timeStep() > 0.0)) throw configError("tilt test: the scene has no time step set");
  const BodyArrays& b = scene.bodies();
  std::vector<Vec3> start;
  start.reserve(watched.size());
  for (std::size_t i : watched) {
    if (i >= b.size())
      throw configError("tilt test: watched body index " + std::to_string(i) + ", the scene has " +
                        std::to_string(b.size()) + " bodies");
    start.push_back(b.position[i]);
  }
  const long holdSteps = std::max(1L, std::lround(t.hold / scene.timeStep()));
  const int angles = static_cast<int>(std::floor((t.maxTilt - t.start) / t.increment + 1e-9));
  std::vector<TiltRow> rows;
  std::vector<double> d(watched.size());
  for (int k = 0; k <= angles; ++k) {
    const double tilt = t.start + k * t.increment;
    scene.setGravity(Eigen::AngleAxisd(tilt * M_PI / 180.0, t.axis) * g0);
    scene.advance(holdSteps);
    TiltRow row;
    row.tilt = tilt;
    row.beyond.assign(t.thresholds.size(), 0);
    for (std::size_t j = 0; j < watched.size(); ++j) {
      const std::size_t i = watched[j];
      d[j] = (b.position[i] - start[j]).norm();
      for (std::size_t m = 0; m < t.thresholds.size(); ++m)
        if (d[j] > t.thresholds[m]) ++row.beyond[m];
      row.maxSpeed = std::max(row.maxSpeed, b.velocity[i].norm());
      row.kineticEnergy += 0.5 * b.mass[i] * b.velocity[i].squaredNorm() +
                           0.5 * b.angularMomentum[i].dot(b.angularVelocity[i]);
    }
    if (!d.empty()) {
      row.maxDisplacement = *std::max_element(d.begin(), d.end());
      std::vector<double> sorted = d;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      row.medianDisplacement = sorted[sorted.size() / 2];
    }
    rows.push_back(row);
    if (onRow) onRow(rows.back());
    if (t.stopFraction > 0.0 && !watched.empty() &&
        static_cast<double>(row.beyond.back()) >=
            t.stopFraction * static_cast<double>(watched.size()))
      break;
  }
  return rows;
}

const TiltRow* firstTiltBeyond(const std::vector<TiltRow>& rows, std::size_t k, std::size_t count) {
  for (const TiltRow& r : rows)
    if (k < r.beyond.size() && r.beyond[k] >= count) return &r;
  return nullptr;
}

}  // namespace armorflow::dem
