#include "armorflow/dem/Revetment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <unistd.h>

#include "armorflow/common/BinaryIo.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Hash.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/PolygonWall.hpp"
#include "armorflow/dem/RevetmentRandom.hpp"
#include "armorflow/dem/RigidShape.hpp"
#include "armorflow/dem/Scene.hpp"

namespace armorflow::dem {
namespace {

const Logger& revetmentLogger() {
  static const Logger log("dem.revetment");
  return log;
}

// Columns of placed balls on a 2-D (x, y) hash grid, for the deposition.
class ColumnHash {
 public:
  explicit ColumnHash(double cell) : cell_(cell) {}
  void add(const BallSpec& b) {
    cells_[key(cellOf(b.centre.x()), cellOf(b.centre.y()))].push_back(balls_.size());
    balls_.push_back(b);
  }
  template <class F>
  void forNear(const Vec3& p, double reach, F&& f) const {
    const long i0 = cellOf(p.x() - reach), i1 = cellOf(p.x() + reach);
    const long j0 = cellOf(p.y() - reach), j1 = cellOf(p.y() + reach);
    for (long i = i0; i <= i1; ++i)
      for (long j = j0; j <= j1; ++j) {
        const auto it = cells_.find(key(i, j));
        if (it == cells_.end()) continue;
        for (std::size_t b : it->second) f(balls_[b]);
      }
  }

 private:
  long cellOf(double v) const { return static_cast<long>(std::floor(v / cell_)); }
  static long long key(long i, long j) {
    return (static_cast<long long>(i) << 32) ^ (j & 0xffffffffLL);
  }
  double cell_;
  std::vector<BallSpec> balls_;
  std::unordered_map<long long, std::vector<std::size_t>> cells_;
};

// Smallest distance of a ball centre from the core surface and the walls, minus its radius.
double clearance(const BallSpec& b, const std::vector<PolygonWall>& walls,
                 const std::vector<PlaneWall>& planes) {
  double c = 1e300;
  for (const auto& t : walls)
    c = std::min(c, (b.centre - t.closestPoint(b.centre)).norm() - b.radius);
  for (const auto& p : planes) c = std::min(c, p.signedDistance(b.centre) - b.radius);
  return c;
}

// Places stones onto the core and the stones placed before (planRevetment; the re-placement of
// loose stones in buildRevetment): a stone's centre of mass over a point uniform on the core
// surface, kept inside the vertical walls, lowered from above: lowest ball just above the core
// surface, lifted until clear of the walls, then onto the placed balls (the surface is a height
// field, so lifting keeps it clear). Of s.placementCandidates such spots the one where the stone
// comes to lie lowest above the core (its centre nearest to the core surface: a builder filling
// the lowest gap first); 1: the first spot (rained at random).
class LayerPlacer {
 public:
  LayerPlacer(const RevetmentSettings& s, const RevetmentGeometry& g, double maxBall)
      : s_(s),
        g_(g),
        tris_(g.coreTriangles()),
        planes_(g.planes()),
        maxBall_(maxBall),
        placed_(2.0 * maxBall) {
    // Triangles weighted by area, for points uniform on the core surface.
    for (const auto& t : tris_) {
      acc_ += 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).norm();
      cum_.push_back(acc_);
    }
    // The core's faces (for the height above the core) and every wall a stone must clear while
    // lowered: those faces and the toe wall.
    for (const auto& t : tris_) coreFaces_.emplace_back(t);
    walls_ = coreFaces_;
    for (const auto& q : g.toeWall()) walls_.emplace_back(q);
  }

  void add(const BallSpec& b) { placed_.add(b); }

  // The centre of mass for a stone of balls `rel` lowered at (at.x, at.y) onto the core, the
  // toe wall and the balls added before (as each candidate spot of place() is).
  Vec3 lowerAt(const std::vector<BallSpec>& rel, const Vec3& at, double nominalDiameter) const {
    Vec3 lo, hi;
    bounds(rel, lo, hi);
    return lower(rel, at, lo, hi, 1e-4 * nominalDiameter);
  }

  // The centre of mass for a stone of balls `rel` (relative to its centre of mass, world axes).
  Vec3 place(const std::vector<BallSpec>& rel, double nominalDiameter, RevetmentRandom& rng) const {
    Vec3 lo, hi;
    bounds(rel, lo, hi);
    const double gap = 1e-4 * nominalDiameter;
    Vec3 best = candidate(rel, lo, hi, gap, rng);
    double bestHeight = s_.placementCandidates > 1 ? aboveCore(best) : 0.0;
    for (int k = 1; k < s_.placementCandidates; ++k) {
      const Vec3 c = candidate(rel, lo, hi, gap, rng);
      const double h = aboveCore(c);
      if (h < bestHeight) {
        best = c;
        bestHeight = h;
      }
    }
    return best;
  }

 private:
  Vec3 candidate(const std::vector<BallSpec>& rel, const Vec3& lo, const Vec3& hi, double gap,
                 RevetmentRandom& rng) const {
    const double pick = rng.uniform() * acc_;
    const std::size_t ti = std::min<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(cum_.begin(), cum_.end(), pick) - cum_.begin()),
        tris_.size() - 1);
    double r1 = rng.uniform(), r2 = rng.uniform();
    if (r1 + r2 > 1.0) {
      r1 = 1.0 - r1;
      r2 = 1.0 - r2;
    }
    const auto& t = tris_[ti];
    return lower(rel, t[0] + r1 * (t[1] - t[0]) + r2 * (t[2] - t[0]), lo, hi, gap);
  }

  static void bounds(const std::vector<BallSpec>& rel, Vec3& lo, Vec3& hi) {
    lo = Vec3::Constant(1e300);
    hi = Vec3::Constant(-1e300);
    for (const auto& b : rel) {
      lo = lo.cwiseMin(b.centre - Vec3::Constant(b.radius));
      hi = hi.cwiseMax(b.centre + Vec3::Constant(b.radius));
    }
  }

  // The stone (balls `rel`, bounding box lo–hi about its centre of mass) kept `gap` inside the
  // end and side walls at the spot p, lowered from above until it rests on the core, the toe
  // wall or the balls placed before.
  Vec3 lower(const std::vector<BallSpec>& rel, Vec3 p, const Vec3& lo, const Vec3& hi,
             double gap) const {
    if (s_.endWalls) p.x() = std::clamp(p.x(), gap - lo.x(), s_.length - gap - hi.x());
    p.y() = std::clamp(p.y(), gap - lo.y(), s_.width - gap - hi.y());
    double z = -1e300;
    for (const auto& b : rel) {
      const Vec3 c = p + b.centre;
      z = std::max(z, g_.coreHeight(c.x(), c.y()) + b.radius - b.centre.z());
    }
    z += gap;
    for (int it = 0; it < 50; ++it) {
      double worst = 1e300;
      for (const auto& b : rel)
        worst = std::min(worst,
                         clearance({Vec3(p.x(), p.y(), z) + b.centre, b.radius}, walls_, planes_));
      if (worst >= gap * 0.5) break;
      z += gap - worst;
    }
    for (const auto& b : rel) {
      const Vec3 c(p.x() + b.centre.x(), p.y() + b.centre.y(), 0.0);
      placed_.forNear(c, b.radius + maxBall_, [&](const BallSpec& o) {
        const double sum = b.radius + o.radius;
        const double dh2 = (c.x() - o.centre.x()) * (c.x() - o.centre.x()) +
                           (c.y() - o.centre.y()) * (c.y() - o.centre.y());
        if (dh2 >= sum * sum) return;
        z = std::max(z, o.centre.z() + std::sqrt(sum * sum - dh2) - b.centre.z() + gap);
      });
    }
    return Vec3(p.x(), p.y(), z);
  }

  double aboveCore(const Vec3& c) const {
    double d = 1e300;
    for (const auto& f : coreFaces_) d = std::min(d, (c - f.closestPoint(c)).norm());
    return d;
  }

  const RevetmentSettings& s_;
  const RevetmentGeometry& g_;
  const std::vector<std::vector<Vec3>>& tris_;
  const std::vector<PlaneWall>& planes_;
  double maxBall_;
  std::vector<double> cum_;
  double acc_ = 0.0;
  std::vector<PolygonWall> coreFaces_, walls_;
  ColumnHash placed_;
};

// The largest ball radius any stone of the grading can have.
double largestBall(const std::vector<ClumpTemplate>& templates,
                   const StoneMassDistribution& masses) {
  double maxBall = 0.0;
  const double dnMax = masses.nominalDiameter(masses.massMax());
  for (const auto& t : templates)
    for (const auto& b : t.balls) maxBall = std::max(maxBall, b.radius * dnMax);
  return maxBall;
}

}  // namespace

std::vector<BallSpec> RevetmentPlan::worldBalls(std::size_t i) const {
  const PlannedStone& s = stones[i];
  const Mat3 R = s.orientation.toRotationMatrix();
  std::vector<BallSpec> out;
  for (const auto& b : templates[s.templateIndex].balls)
    out.push_back({s.position + R * (b.centre * s.nominalDiameter), b.radius * s.nominalDiameter});
  return out;
}

RevetmentPlan planRevetment(const RevetmentSettings& s, const RevetmentGeometry& g) {
  if (s.templatesPerShape < 1 || s.templatesPerShape > 50)
    throw configError(fmt() << "revetment.templates_per_shape = " << s.templatesPerShape
                            << ": expected 1 … 50");
  if (s.placementCandidates < 1 || s.placementCandidates > 1000)
    throw configError(fmt() << "revetment.placement_candidates = " << s.placementCandidates
                            << ": expected 1 … 1000");
  if (s.placementBands < 1 || s.placementBands > 50)
    throw configError(fmt() << "revetment.placement_bands = " << s.placementBands
                            << ": expected 1 … 50");
  double mixSum = 0.0;
  for (double m : s.shapeMix) {
    if (!(m >= 0.0)) throw configError("revetment.shape_mix: expected three fractions >= 0");
    mixSum += m;
  }
  if (!(mixSum > 0.0)) throw configError("revetment.shape_mix: the fractions must not all be 0");
  const StoneMassDistribution masses(s.grading, s.density);
  RevetmentRandom rng(s.seed);

  RevetmentPlan plan;
  plan.templates = makeClumpTemplateSet(s.ballsPerClump, s.templatesPerShape, rng.split());
  plan.layerVolume = g.coreArea() * s.layerThickness;
  plan.meanStoneVolume = masses.mean() / s.density;
  const std::size_t n =
      s.stoneCount > 0 ? static_cast<std::size_t>(s.stoneCount)
                       : static_cast<std::size_t>(std::llround(
                             plan.layerVolume * (1.0 - s.targetPorosity) / plan.meanStoneVolume));
  if (n == 0) throw configError("revetment: the layer holds no stone; enlarge the geometry");

  LayerPlacer placer(s, g, largestBall(plan.templates, masses));

  for (std::size_t i = 0; i < n; ++i) {
    PlannedStone st;
    // Shape category by the mix, then one of its templates.
    double u = rng.uniform() * mixSum;
    int shape = 0;
    while (shape < 2 && u >= s.shapeMix[static_cast<std::size_t>(shape)]) {
      u -= s.shapeMix[static_cast<std::size_t>(shape)];
      ++shape;
    }
    st.templateIndex = static_cast<std::size_t>(shape * s.templatesPerShape) +
                       std::min(static_cast<std::size_t>(rng.uniform() * s.templatesPerShape),
                                static_cast<std::size_t>(s.templatesPerShape - 1));
    st.mass = masses.sample(rng);
    st.nominalDiameter = masses.nominalDiameter(st.mass);
    st.orientation = rng.rotation();
    // Balls relative to the centre of mass.
    const Mat3 R = st.orientation.toRotationMatrix();
    const ClumpTemplate& tpl = plan.templates[st.templateIndex];
    std::vector<BallSpec> rel;
    for (const auto& b : tpl.balls)
      rel.push_back({R * (b.centre * st.nominalDiameter), b.radius * st.nominalDiameter});
    const Vec3 best = placer.place(rel, st.nominalDiameter, rng);
    st.position = best;
    for (const auto& b : rel) placer.add({st.position + b.centre, b.radius});
    plan.stones.push_back(st);
  }
  return plan;
}

RevetmentControlVolume defaultControlVolume(const RevetmentGeometry& g, double dn50) {
  const RevetmentSettings& s = g.settings();
  RevetmentControlVolume cv;
  cv.x0 = g.fullBegin() + dn50;
  cv.x1 = g.fullEnd() - dn50;
  cv.a0 = dn50;
  cv.a1 = g.slopeLength() - dn50;
  cv.d0 = 0.1 * s.layerThickness;
  cv.d1 = 0.7 * s.layerThickness;
  return cv;
}

double solidFraction(std::span<const Vec3> centres, std::span<const double> radii,
                     const RevetmentGeometry& g, const RevetmentControlVolume& cv, double h) {
  if (!(cv.x1 > cv.x0 && cv.a1 > cv.a0 && cv.d1 > cv.d0))
    throw configError("revetment: the control volume is empty; enlarge the reach or the slope");
  double rMax = 0.0;
  for (double r : radii) rMax = std::max(rMax, r);
  const double cell = std::max(2.0 * rMax, h);
  std::unordered_map<long long, std::vector<std::size_t>> hash;
  const auto key = [&](const Vec3& p) {
    const long long i = static_cast<long long>(std::floor(p.x() / cell)) & 0x1fffff;
    const long long j = static_cast<long long>(std::floor(p.y() / cell)) & 0x1fffff;
    const long long k = static_cast<long long>(std::floor(p.z() / cell)) & 0x1fffff;
    return (i << 42) | (j << 21) | k;
  };
  for (std::size_t b = 0; b < centres.size(); ++b) hash[key(centres[b])].push_back(b);
  const RevetmentSettings& s = g.settings();
  const Vec3 crest(0.0, g.crestY(), s.crestHeight);
  const Vec3 along = Vec3(0.0, s.toeY - g.crestY(), -s.crestHeight) / g.slopeLength();
  const Vec3 n = g.slopeNormal();
  const int nx = std::max(1, static_cast<int>(std::round((cv.x1 - cv.x0) / h)));
  const int na = std::max(1, static_cast<int>(std::round((cv.a1 - cv.a0) / h)));
  const int nd = std::max(1, static_cast<int>(std::round((cv.d1 - cv.d0) / h)));
  long inside = 0;
#pragma omp parallel for reduction(+ : inside) schedule(static)
  for (int i = 0; i < nx; ++i) {
    const double x = cv.x0 + (i + 0.5) * (cv.x1 - cv.x0) / nx;
    for (int a = 0; a < na; ++a)
      for (int d = 0; d < nd; ++d) {
        Vec3 p = crest + (cv.a0 + (a + 0.5) * (cv.a1 - cv.a0) / na) * along +
                 (cv.d0 + (d + 0.5) * (cv.d1 - cv.d0) / nd) * n;
        p.x() = x;
        bool hit = false;
        for (int di = -1; di <= 1 && !hit; ++di)
          for (int dj = -1; dj <= 1 && !hit; ++dj)
            for (int dk = -1; dk <= 1 && !hit; ++dk) {
              const auto it = hash.find(key(p + cell * Vec3(di, dj, dk)));
              if (it == hash.end()) continue;
              for (std::size_t b : it->second)
                if ((centres[b] - p).squaredNorm() <= radii[b] * radii[b]) {
                  hit = true;
                  break;
                }
            }
        if (hit) ++inside;
      }
  }
  return static_cast<double>(inside) / (static_cast<double>(nx) * na * nd);
}

namespace {
// Settled-state cache file: magic, version, FNV-1a 64 of the payload, payload length, payload.
// Payload: the settling figures of the report, the planned stones kept (count, indices), then
// Scene::save of the settled scene.
constexpr char kCacheMagic[8] = {'A', 'F', 'R', 'E', 'V', 'C', 'A', 'C'};
constexpr std::uint32_t kCacheVersion = 2;  // 2: the removed stones and the kept list

using binary::put;
template <class T>
T getRaw(std::istream& in) {  // a short read leaves `in` failed: checked after the fields
  T v{};
  (void)binary::read(in, v);
  return v;
}

// The settled layer read from a cache file: the settling figures, which planned stones it holds
// (the build may have removed some, RevetmentSettings::removeLooseStones) and the scene state.
struct CachedBuild {
  RevetmentReport figures;
  std::vector<std::size_t> kept;
  std::string sceneState;
};

// True when the file was there and intact (then `out` holds it); a damaged or foreign file is
// reported and the build settles as without a cache. Whether the state fits the planned stones
// is Scene::restore's check, made by the caller.
bool readSettledCache(const std::string& path, std::size_t plannedStones, CachedBuild& out,
                      const Logger& log) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) return false;  // no cache yet
  std::ifstream f(path, std::ios::binary);
  std::string all(static_cast<std::size_t>(bytes), '\0');
  f.read(all.data(), static_cast<std::streamsize>(all.size()));
  if (!f) all.clear();
  const std::size_t head = 8 + 4 + 8 + 8;
  auto refuse = [&](const std::string& why) {
    log.warning("revetment build cache " + path + ": " + why + "; settling the layer instead");
    return false;
  };
  if (all.size() < head || std::memcmp(all.data(), kCacheMagic, 8) != 0)
    return refuse("not a build-cache file");
  std::uint32_t ver = 0;
  std::uint64_t sum = 0, len = 0;
  std::memcpy(&ver, all.data() + 8, 4);
  std::memcpy(&sum, all.data() + 12, 8);
  std::memcpy(&len, all.data() + 20, 8);
  if (ver != kCacheVersion)
    return refuse("version " + std::to_string(ver) + ", expected " + std::to_string(kCacheVersion));
  if (len != all.size() - head) return refuse("truncated");
  const std::string payload = all.substr(head);
  if (fnv1a64(payload) != sum) return refuse("checksum mismatch");
  std::istringstream in(payload, std::ios::binary);
  RevetmentReport& r = out.figures;
  r.settled = getRaw<std::uint8_t>(in) != 0;
  r.settleTime = getRaw<double>(in);
  r.settleSteps = getRaw<std::int64_t>(in);
  r.settleTimeStep = getRaw<double>(in);
  r.maxSpeed = getRaw<double>(in);
  r.kineticEnergy = getRaw<double>(in);
  const auto n = getRaw<std::uint64_t>(in);
  if (!in || n > plannedStones) return refuse("truncated or of another plan");
  out.kept.resize(static_cast<std::size_t>(n));
  for (auto& k : out.kept) {
    k = static_cast<std::size_t>(getRaw<std::uint64_t>(in));
    if (k >= plannedStones || (&k != out.kept.data() && k <= *(&k - 1)))
      return refuse("stone list of another plan");
  }
  if (!in) return refuse("truncated");
  out.sceneState = payload.substr(static_cast<std::size_t>(in.tellg()));
  return true;
}

void writeSettledCache(const std::string& path, const Scene& scene, const RevetmentReport& rep,
                       const std::vector<std::size_t>& kept, const Logger& log) {
  std::ostringstream o(std::ios::binary);
  put(o, static_cast<std::uint8_t>(rep.settled ? 1 : 0));
  put(o, rep.settleTime);
  put(o, static_cast<std::int64_t>(rep.settleSteps));
  put(o, rep.settleTimeStep);
  put(o, rep.maxSpeed);
  put(o, rep.kineticEnergy);
  put(o, static_cast<std::uint64_t>(kept.size()));
  for (std::size_t k : kept) put(o, static_cast<std::uint64_t>(k));
  scene.save(o);
  const std::string payload = o.str();
  std::error_code ec;
  const auto dir = std::filesystem::path(path).parent_path();
  if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  const std::string tmp = path + ".part." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(kCacheMagic, 8);
    put(f, kCacheVersion);
    put(f, fnv1a64(payload));
    put(f, static_cast<std::uint64_t>(payload.size()));
    f.write(payload.data(), static_cast<std::streamsize>(payload.size()));
    if (!f) {
      std::filesystem::remove(tmp, ec);
      log.warning("revetment build cache " + path + ": could not be written (not kept)");
      return;
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    log.warning("revetment build cache " + path + ": could not be written (not kept)");
  }
}

// Where a stone's definition frame is: the plan's pose, or the pose a settled scene moved it to.
struct Pose {
  Vec3 position{0, 0, 0};
  Quat orientation = Quat::Identity();
};

void addWalls(const RevetmentGeometry& geom, Scene& scene) {
  for (const auto& p : geom.planes()) scene.addPlane(p.point, p.normal);
  for (const auto& t : geom.coreTriangles()) scene.addPolygon(t);
  for (const auto& q : geom.toeWall()) scene.addPolygon(q);
}

// Adds the planned stones `which` at `poses` (one per entry of `which`) and fills the report's
// body list and mass figures.
void addStones(const std::vector<RigidShape>& shapes, const RevetmentPlan& plan,
               const std::vector<std::size_t>& which, const std::vector<Pose>& poses, Scene& scene,
               RevetmentReport& rep) {
  rep.bodies.clear();
  rep.ballCount = 0;
  rep.totalMass = 0.0;
  double sumD = 0.0;
  std::vector<double> stoneMass;
  for (std::size_t k = 0; k < which.size(); ++k) {
    const std::size_t i = which[k];
    rep.bodies.push_back(scene.addBody(shapes[i], poses[k].position, poses[k].orientation));
    rep.ballCount += plan.templates[plan.stones[i].templateIndex].balls.size();
    stoneMass.push_back(shapes[i].mass());
    rep.totalMass += shapes[i].mass();
    sumD += plan.stones[i].nominalDiameter;
  }
  const double nStones = static_cast<double>(stoneMass.size());
  rep.meanMass = rep.totalMass / nStones;
  double var = 0.0;
  for (double m : stoneMass) var += (m - rep.meanMass) * (m - rep.meanMass);
  rep.sdMass = std::sqrt(var / std::max(1.0, nStones - 1.0));
  rep.meanNominalDiameter = sumD / nStones;
}

// The settling figures of `from` (a cached build's or a trial scene's) in `to`.
void takeSettleFigures(const RevetmentReport& from, RevetmentReport& to) {
  to.settled = from.settled;
  to.settleTime = from.settleTime;
  to.settleSteps = from.settleSteps;
  to.settleTimeStep = from.settleTimeStep;
  to.maxSpeed = from.maxSpeed;
  to.kineticEnergy = from.kineticEnergy;
}

// The planned stones not kept (removed as loose) and their mass.
void takeRemoved(const std::vector<std::size_t>& all, const std::vector<std::size_t>& kept,
                 const std::vector<RigidShape>& shapes, RevetmentReport& rep) {
  rep.removedStones.clear();
  std::set_difference(all.begin(), all.end(), kept.begin(), kept.end(),
                      std::back_inserter(rep.removedStones));
  rep.removedMass = 0.0;
  for (std::size_t i : rep.removedStones) rep.removedMass += shapes[i].mass();
}

// The log line of a settling round that found `which` (plan indices) of `of` stones outside the
// layer: their count, mass and indices, what happens to them (`fate`, under config key `key`)
// and to the rest (`after`).
std::string looseStonesMessage(const std::vector<std::size_t>& which, std::size_t of,
                               const std::vector<RigidShape>& shapes, const char* fate,
                               const char* key, const std::string& after) {
  std::ostringstream ids;
  double mass = 0.0;
  for (std::size_t k = 0; k < which.size(); ++k) {
    ids << (k ? ", " : "") << which[k];
    mass += shapes[which[k]].mass();
  }
  return std::string(fmt() << "revetment: " << which.size() << " of " << of << " stone(s) (" << mass
                           << " kg) came to rest on the flume floor outside the layer and are "
                           << fate << " (" << key << "; planned stones " << ids.str() << "); "
                           << after);
}

std::vector<Pose> plannedPoses(const RevetmentPlan& plan, const std::vector<std::size_t>& which) {
  std::vector<Pose> out;
  for (std::size_t i : which) out.push_back({plan.stones[i].position, plan.stones[i].orientation});
  return out;
}

// The balls of planned stone i with its definition frame at `pose`.
std::vector<BallSpec> placedBalls(const RevetmentPlan& plan, std::size_t i, const Pose& pose) {
  const PlannedStone& st = plan.stones[i];
  std::vector<BallSpec> out;
  for (const auto& b : plan.templates[st.templateIndex].balls)
    out.push_back({pose.position + pose.orientation * (b.centre * st.nominalDiameter),
                   b.radius * st.nominalDiameter});
  return out;
}

// The settling of the stones rep.bodies (RevetmentSettings: soft phase, stiffness ramp, final
// parameters, then undamped), or with `fromRest` only the final-parameter phases (for stones
// placed where a settled scene had them). Leaves the settling contact model, time step and
// damping set; fills rep.settled, maxSpeed, kineticEnergy, settleTimeStep and returns the index
// into rep.bodies of the fastest stone at the end.
std::size_t settleStones(const RevetmentSettings& s, const RevetmentPlan& plan,
                         const std::vector<std::size_t>& which, Scene& scene, RevetmentReport& rep,
                         bool fromRest, const Logger& log) {
  const BodyArrays& bodies = scene.bodies();
  std::vector<double> outer(which.size());
  for (std::size_t k = 0; k < which.size(); ++k)
    outer[k] = plan.templates[plan.stones[which[k]].templateIndex].outerRadius *
               plan.stones[which[k]].nominalDiameter;
  const auto useStiffness = [&](double factor) {
    ContactParams p = s.settleContact, w = s.settleWallContact;
    p.kn *= factor;
    p.ks *= factor;
    w.kn *= factor;
    w.ks *= factor;
    scene.setContactModel(makeContactModel("linear", p, w, s.settleRollingResistance));
    const double dt = s.settleTimeStepFactor * scene.criticalTimeStep();
    scene.setTimeStep(dt);
    return dt;
  };
  std::size_t fastest = 0;  // index into rep.bodies of the fastest stone at the last measure
  const auto measure = [&]() {
    double vmax = 0.0, ke = 0.0;
    for (std::size_t i = 0; i < rep.bodies.size(); ++i) {
      const std::size_t b = rep.bodies[i];
      const double v = bodies.velocity[b].norm() + bodies.angularVelocity[b].norm() * outer[i];
      if (v > vmax) fastest = i;
      vmax = std::max(vmax, v);
      ke += 0.5 * bodies.mass[b] * bodies.velocity[b].squaredNorm() +
            0.5 * bodies.angularMomentum[b].dot(bodies.angularVelocity[b]);
    }
    rep.maxSpeed = vmax;
    rep.kineticEnergy = ke;
  };
  // Runs until quiet (every stone slower than settleSpeed at 5 checks 0.01 s apart, after
  // minTime) or maxTime; returns whether it became quiet.
  const auto runUntilQuiet = [&](double dt, double minTime, double maxTime) {
    const long chunk = std::max(1L, static_cast<long>(std::lround(0.01 / dt)));
    const double start = scene.time();
    int quiet = 0;
    while (scene.time() - start < maxTime) {
      scene.advance(chunk);
      measure();
      quiet = (rep.maxSpeed < s.settleSpeed && scene.time() - start >= minTime) ? quiet + 1 : 0;
      if (quiet >= 5) return true;
    }
    return false;
  };
  bool quiet = false;
  if (fromRest) {
    rep.settleTimeStep = useStiffness(1.0);
    scene.setLocalDamping(s.settleLocalDamping);
    quiet = runUntilQuiet(rep.settleTimeStep, 0.05, s.settleMaxTime);
  } else {
    // The soft phase never goes below 1e6 N/m (softer contacts would overlap too much under the
    // weight of the layer), nor above the final stiffness.
    const double kFinal = std::max(s.settleContact.kn, s.settleWallContact.kn);
    const double soft = std::clamp(std::max(s.settleSoftening, 1e6 / kFinal), 1e-6, 1.0);
    rep.settleTimeStep = useStiffness(soft);
    scene.setLocalDamping(s.settleLocalDamping);
    // Settled = quiet at the end with the final parameters (and, when the settling was damped,
    // without the damping); a soft phase that ends at its time limit is only logged.
    quiet = runUntilQuiet(rep.settleTimeStep, 0.1, s.settleMaxTime);
    if (soft < 1.0) {
      if (!quiet)
        log.info(std::string(fmt() << "revetment: soft settling phase ended at settle.max_time = "
                                   << s.settleMaxTime << " s with the fastest stone at "
                                   << rep.maxSpeed << " m/s; ramping the stiffness up"));
      const int stages = std::max(1, s.settleRampStages);
      for (int k = 1; k <= stages; ++k) {
        const double dt = useStiffness(std::pow(soft, 1.0 - static_cast<double>(k) / stages));
        scene.advance(std::max(1L, static_cast<long>(std::lround(s.settleRampTime / dt))));
      }
      quiet = runUntilQuiet(scene.timeStep(), 0.05, s.settleMaxTime);
    }
  }
  if (s.settleLocalDamping > 0.0) {
    // Without the damping the layer must stay quiet (or become so) with the final parameters.
    scene.setLocalDamping(0.0);
    quiet = runUntilQuiet(scene.timeStep(), 0.05, s.settleMaxTime);
  }
  rep.settled = quiet;
  return fastest;
}

}  // namespace

bool outsideLayer(const RevetmentSettings& s, const RevetmentGeometry& geom, const Vec3& p,
                  double dn50) {
  const double x = std::clamp(p.x(), 0.0, s.length);
  if (p.z() - geom.coreHeight(x, std::clamp(p.y(), 0.0, s.width)) >= dn50) return false;
  const double foot = geom.footY(x);
  return p.x() < -0.5 * dn50 || p.x() > s.length + 0.5 * dn50 || p.y() > foot + 0.5 * dn50;
}

RevetmentReport buildRevetment(const RevetmentSettings& s, Scene& scene) {
  return buildRevetment(s, scene, revetmentLogger());
}

RevetmentReport buildRevetment(const RevetmentSettings& s, Scene& scene, const Logger& log) {
  const auto t0 = std::chrono::steady_clock::now();
  const RevetmentGeometry geom(s);
  const RevetmentPlan plan = planRevetment(s, geom);
  std::vector<RigidShape> shapes;
  for (const PlannedStone& st : plan.stones) {
    std::vector<BallSpec> balls;
    for (const auto& b : plan.templates[st.templateIndex].balls)
      balls.push_back({b.centre * st.nominalDiameter, b.radius * st.nominalDiameter});
    // The template is in its principal frame with the COM at 0, so the definition frame is the
    // body frame up to the integration error of the octree (16 cells per radius: ≈ 0.1 %).
    shapes.push_back(RigidShape::clump(balls, s.density, 16));
  }
  std::vector<std::size_t> all(plan.stones.size());
  std::iota(all.begin(), all.end(), std::size_t{0});

  // The scene's settings the settling keeps (and a trial scene copies), restored at the end.
  const ContactModel& prev = scene.contactModel();
  const std::string prevName(prev.name());
  const ContactParams prevStone = prev.stoneParams(), prevWall = prev.wallParams();
  const bool prevRolling = prev.rollingResistance();
  const double prevDt = scene.timeStep(), prevTime = scene.time();
  const double prevDamping = scene.localDamping();
  const int prevThreads = scene.threads();
  const int settleThreads = s.threads > 0 ? s.threads : prevThreads;

  RevetmentReport rep;
  std::vector<std::size_t> kept = all;
  CachedBuild cached;
  bool fromCache = false;
  if (!s.cacheFile.empty() && readSettledCache(s.cacheFile, plan.stones.size(), cached, log)) {
    // Scene::restore checks the bodies, balls and walls and reads everything before it changes
    // the scene; a scratch scene built the same way takes the check, so a refused file leaves
    // `scene` untouched (its stone list may differ from the plan's).
    Scene scratch;
    RevetmentReport scratchRep;
    addWalls(geom, scratch);
    addStones(shapes, plan, cached.kept, plannedPoses(plan, cached.kept), scratch, scratchRep);
    try {
      std::istringstream in(cached.sceneState, std::ios::binary);
      scratch.restore(in);
      fromCache = true;
    } catch (const Error& e) {
      log.warning("revetment build cache " + s.cacheFile + ": " + e.what() +
                  "; settling the layer instead");
    }
  }
  if (fromCache) {
    kept = cached.kept;
    addWalls(geom, scene);
    addStones(shapes, plan, kept, plannedPoses(plan, kept), scene, rep);
    std::istringstream in(cached.sceneState, std::ios::binary);
    scene.restore(in);
    takeSettleFigures(cached.figures, rep);
    takeRemoved(all, kept, shapes, rep);
    rep.fromCache = true;
  } else {
    std::size_t fastest = 0;
    const long startSteps = scene.stepCount();
    const double maxBall = largestBall(plan.templates, StoneMassDistribution(s.grading, s.density));
    // A fresh scene for a settling trial, with the settings of `scene` the settling keeps.
    const auto newTrial = [&](double time) {
      auto trial = std::make_unique<Scene>();
      trial->setGravity(scene.gravity());
      trial->setSkin(scene.skin());
      trial->setMaxOverlapRatio(scene.maxOverlapRatio());
      trial->setThreads(settleThreads);
      trial->setTime(time);
      addWalls(geom, *trial);
      return trial;
    };
    // Where each stone's definition frame went in a settled trial: the rigid motion of its body
    // from the start (x0, q0: the bodies' poses when added) applied to its pose then.
    const auto settledPose = [](const BodyArrays& tb, std::size_t b, const Pose& start,
                                const Vec3& x0, const Quat& q0) {
      const Quat r = (tb.orientation[b] * q0.conjugate()).normalized();
      return Pose{tb.position[b] + r * (start.position - x0), (r * start.orientation).normalized()};
    };
    // The start poses of all stones, in plan order (`all` is 0 … n − 1): the plan's, or with
    // placementBands > 1 where the band build left them (settled: the rounds below then start
    // from rest).
    std::vector<Pose> poses = plannedPoses(plan, all);
    long bandSteps = 0;
    double bandTime = prevTime;
    const bool banded = s.placementBands > 1 && all.size() > 1;
    if (banded) {
      // Bands by the planned height of the stones' centres, equal in number, from the bottom up:
      // band b holds the stones of rank [b n / N, (b + 1) n / N) in height.
      const std::size_t nb =
          std::min<std::size_t>(static_cast<std::size_t>(s.placementBands), all.size());
      std::vector<std::size_t> byHeight = all;
      std::stable_sort(byHeight.begin(), byHeight.end(), [&](std::size_t a, std::size_t b) {
        return plan.stones[a].position.z() < plan.stones[b].position.z();
      });
      std::vector<std::size_t> bandOf(all.size());
      for (std::size_t r = 0; r < byHeight.size(); ++r) bandOf[byHeight[r]] = r * nb / all.size();
      std::vector<bool> inScene(all.size(), false);
      for (std::size_t band = 0; band < nb; ++band) {
        // The stones of the bands so far, in plan order: the earlier ones where they settled,
        // this band's lowered at their planned spot and orientation onto the settled stones.
        std::unique_ptr<Scene> trial = newTrial(bandTime);
        std::vector<std::size_t> members;
        std::vector<Pose> start;
        LayerPlacer placer(s, geom, maxBall);
        for (std::size_t i : all)
          if (inScene[i])
            for (const auto& b : placedBalls(plan, i, poses[i])) placer.add(b);
        std::size_t added = 0;
        double top = -1e300;
        for (std::size_t i : all) {
          if (bandOf[i] == band) {
            const PlannedStone& st = plan.stones[i];
            std::vector<BallSpec> rel = plan.worldBalls(i);
            for (auto& b : rel) b.centre -= st.position;
            const Vec3 c = placer.lowerAt(rel, st.position, st.nominalDiameter);
            for (const auto& b : rel) placer.add({c + b.centre, b.radius});
            poses[i] = {c, st.orientation};
            inScene[i] = true;
            ++added;
            top = std::max(top, st.position.z());
          }
          if (inScene[i]) {
            members.push_back(i);
            start.push_back(poses[i]);
          }
        }
        RevetmentReport bandRep;
        addStones(shapes, plan, members, start, *trial, bandRep);
        const std::vector<Vec3> x0 = trial->bodies().position;
        const std::vector<Quat> q0 = trial->bodies().orientation;
        settleStones(s, plan, members, *trial, bandRep, false, log);
        bandSteps += trial->stepCount();
        const double bandStart = bandTime;
        bandTime = trial->time();
        std::size_t outside = 0;
        for (std::size_t k = 0; k < members.size(); ++k) {
          const std::size_t b = bandRep.bodies[k];
          poses[members[k]] = settledPose(trial->bodies(), b, start[k], x0[b], q0[b]);
          if (outsideLayer(s, geom, trial->bodies().position[b], bandRep.meanNominalDiameter))
            ++outside;
        }
        rep.bandStones.push_back(added);
        log.info(std::string(
            fmt() << "revetment: band " << band + 1 << " of " << nb
                  << " (revetment.placement_bands): " << added << " stones planned up to z = "
                  << top << " m lowered onto the bands below; " << members.size()
                  << " stones settled " << (bandRep.settled ? "" : "NOT ") << "in "
                  << bandTime - bandStart << " s simulated, " << outside << " outside the layer"));
      }
    }
    if (!s.removeLooseStones) {
      addWalls(geom, scene);
      addStones(shapes, plan, all, poses, scene, rep);
      scene.setThreads(settleThreads);
      scene.setTime(bandTime);
      fastest = settleStones(s, plan, all, scene, rep, banded, log);
      rep.settleSteps = scene.stepCount() - startSteps + bandSteps;
    } else {
      // Settle the planned stones in a trial scene and keep those in the layer: a stone the build
      // left on the flume floor outside the layer is not part of the revetment (a builder in the
      // flume would not leave it there; in the flow it would roll off and count as displaced).
      // The kept stones are placed where the trial had them (the rigid motion of each stone
      // applied to its definition frame), at rest, and settle again with the final parameters
      // in a new trial (the contact history is not carried over), until no stone is outside the
      // layer or maxRounds trials; `scene` then takes the last trial's state, bit for bit.
      // With replaceLooseStones the rounds before the last two put the loose stones back into
      // the layer (LayerPlacer on the settled stones: each goes, as it lies, to the spot of
      // placementCandidates nearest the core, the layer's lowest gaps first) instead of
      // removing them; the last two rounds remove as without it.
      const int maxRounds = s.replaceLooseStones ? 6 : 4;
      RevetmentRandom replaceRng(s.seed ^ 0x5265706c61636521ULL);
      long trialSteps = bandSteps;
      double trialTime = bandTime;
      std::unique_ptr<Scene> trial;
      RevetmentReport trialRep;
      for (int round = 0; round < maxRounds; ++round) {
        trial = newTrial(trialTime);
        trialRep = RevetmentReport{};
        addStones(shapes, plan, kept, poses, *trial, trialRep);
        const std::vector<Vec3> x0 = trial->bodies().position;
        const std::vector<Quat> q0 = trial->bodies().orientation;
        fastest = settleStones(s, plan, kept, *trial, trialRep, round > 0 || banded, log);
        trialSteps += trial->stepCount();
        trialTime = trial->time();
        const BodyArrays& tb = trial->bodies();
        std::vector<std::size_t> stay, out;
        std::vector<Pose> moved;
        std::vector<bool> loose(kept.size(), false);
        for (std::size_t k = 0; k < kept.size(); ++k) {
          const std::size_t b = trialRep.bodies[k], i = kept[k];
          if (outsideLayer(s, geom, tb.position[b], trialRep.meanNominalDiameter)) {
            out.push_back(i);
            loose[k] = true;
            continue;
          }
          stay.push_back(i);
          moved.push_back(settledPose(tb, b, poses[k], x0[b], q0[b]));
        }
        if (out.empty()) break;
        if (s.replaceLooseStones && round + 2 < maxRounds) {
          // Each loose stone picked up and laid into the settled layer's lowest gap.
          std::vector<std::vector<std::size_t>> ballsOf(tb.position.size());
          const BallArrays& balls = trial->balls();
          for (std::size_t j = 0; j < balls.size(); ++j) ballsOf[balls.body[j]].push_back(j);
          LayerPlacer placer(s, geom, maxBall);
          for (std::size_t k = 0; k < kept.size(); ++k)
            if (!loose[k])
              for (std::size_t j : ballsOf[trialRep.bodies[k]])
                placer.add({balls.position[j], balls.radius[j]});
          std::vector<Pose> nextPoses;
          std::size_t m = 0;  // index into `moved` (the staying stones, in kept order)
          for (std::size_t k = 0; k < kept.size(); ++k) {
            if (!loose[k]) {
              nextPoses.push_back(moved[m++]);
              continue;
            }
            const std::size_t b = trialRep.bodies[k], i = kept[k];
            std::vector<BallSpec> rel;
            for (std::size_t j : ballsOf[b])
              rel.push_back({balls.position[j] - tb.position[b], balls.radius[j]});
            const Vec3 c = placer.place(rel, plan.stones[i].nominalDiameter, replaceRng);
            for (const auto& r : rel) placer.add({c + r.centre, r.radius});
            const Quat q = (tb.orientation[b] * q0[b].conjugate()).normalized();
            nextPoses.push_back(
                {c + q * (poses[k].position - x0[b]), (q * poses[k].orientation).normalized()});
          }
          log.info(looseStonesMessage(out, kept.size(), shapes,
                                      "put back into the layer's lowest gaps",
                                      "revetment.replace_loose_stones", "all settle again"));
          poses = std::move(nextPoses);
          continue;
        }
        if (round + 1 == maxRounds) {
          log.warning(std::string(
              fmt() << "revetment: " << out.size()
                    << " stones still came to rest outside the layer after " << maxRounds
                    << " settling rounds (revetment.remove_loose_stones); they are kept"));
          break;
        }
        log.info(looseStonesMessage(out, kept.size(), shapes, "removed",
                                    "revetment.remove_loose_stones",
                                    "the other " + std::to_string(stay.size()) + " settle again"));
        kept = std::move(stay);
        poses = std::move(moved);
      }
      // `scene` takes the last trial's settled state (same stones at the same start poses).
      addWalls(geom, scene);
      scene.setThreads(settleThreads);
      addStones(shapes, plan, kept, poses, scene, rep);
      {
        std::stringstream state(std::ios::in | std::ios::out | std::ios::binary);
        trial->save(state);
        scene.restore(state);
      }
      takeSettleFigures(trialRep, rep);
      rep.settleSteps = trialSteps;  // of every round
      takeRemoved(all, kept, shapes, rep);
    }
    rep.settleTime = scene.time() - prevTime;
    if (!rep.settled) {
      // Where the fastest stone is: a stone the build left on the flume floor beyond the layer's
      // foot (or beyond the reach) rolls on while the layer itself is at rest.
      const Vec3 p = scene.bodies().position[rep.bodies[fastest]];
      const bool outside = outsideLayer(s, geom, p, rep.meanNominalDiameter);
      log.warning(std::string(
          fmt() << "revetment did not settle within revetment.settle.max_time = " << s.settleMaxTime
                << " s: fastest stone " << rep.maxSpeed
                << " m/s, expected below revetment.settle.speed = " << s.settleSpeed
                << " m/s; that stone (body " << rep.bodies[fastest] << ") is at (" << p.x() << ", "
                << p.y() << ", " << p.z() << ") m, "
                << (outside ? "on the flume floor outside the layer (beyond its foot or the "
                              "reach): the layer itself may be at rest"
                            : "in the layer")));
    }
    scene.setContactModel(makeContactModel(prevName, prevStone, prevWall, prevRolling));
    scene.setLocalDamping(prevDamping);
    if (prevDt > 0.0) scene.setTimeStep(prevDt);
    scene.setTime(prevTime);
    scene.setThreads(prevThreads);
    // The run continues from the saved state restored (the Verlet list rebuilt at the settled
    // positions, the contact history carried over): exactly what a build from the cache gives,
    // so a run does not depend on whether its layer was settled or read back.
    {
      std::stringstream settled(std::ios::in | std::ios::out | std::ios::binary);
      scene.save(settled);
      scene.restore(settled);
    }
    if (!s.cacheFile.empty()) writeSettledCache(s.cacheFile, scene, rep, kept, log);
  }

  // Layer porosity and thickness.
  const double dn50 = rep.meanNominalDiameter;
  rep.controlVolume = defaultControlVolume(geom, dn50);
  const BallArrays& balls = scene.balls();
  rep.layerPorosity =
      1.0 - solidFraction(balls.position, balls.radius, geom, rep.controlVolume, 0.004);
  RevetmentControlVolume full = rep.controlVolume;
  full.d0 = 0.0;
  full.d1 = s.layerThickness;
  rep.fullLayerPorosity = 1.0 - solidFraction(balls.position, balls.radius, geom, full, 0.004);
  {
    const int nx = std::max(1, static_cast<int>((full.x1 - full.x0) / dn50));
    const int na = std::max(1, static_cast<int>((full.a1 - full.a0) / dn50));
    std::vector<double> top(static_cast<std::size_t>(nx * na), 0.0);
    for (std::size_t b = 0; b < balls.size(); ++b) {
      const Vec3& p = balls.position[b];
      const double a = geom.alongSlope(p);
      const int i = static_cast<int>(std::floor((p.x() - full.x0) / (full.x1 - full.x0) * nx));
      const int j = static_cast<int>(std::floor((a - full.a0) / (full.a1 - full.a0) * na));
      if (i < 0 || i >= nx || j < 0 || j >= na) continue;
      double& t = top[static_cast<std::size_t>(i + nx * j)];
      t = std::max(t, geom.normalDistance(p) + balls.radius[b]);
    }
    rep.meanLayerThickness =
        std::accumulate(top.begin(), top.end(), 0.0) / static_cast<double>(top.size());
  }
  rep.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log.info(std::string(
      fmt() << "revetment: " << rep.bodies.size() << " stones (" << rep.ballCount << " balls, "
            << rep.totalMass << " kg) settled " << (rep.settled ? "" : "NOT ") << "in "
            << rep.settleTime << " s simulated (" << rep.settleSteps << " steps), layer porosity "
            << rep.layerPorosity << " (full thickness " << rep.fullLayerPorosity
            << "), mean thickness " << rep.meanLayerThickness << " m, " << rep.wallSeconds
            << " s wall" << (rep.fromCache ? " (settled state from the build cache)" : "")
            << (!rep.removedStones.empty()
                    ? std::string(fmt() << "; " << rep.removedStones.size()
                                        << " planned stone(s) removed from the flume floor")
                    : std::string())));
  return rep;
}

}  // namespace armorflow::dem
