#include "armorflow/dem/DemConfig.hpp"

#include <cmath>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/ScenarioRegistry.hpp"

namespace armorflow::dem {
namespace {

Vec3 toVec(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

void declareContactSet(config::Schema& s, const std::string& p, const std::string& what) {
  s.number(p + ".kn", 1.0e4, 1e-6, 1e15, "N/m", what + ": normal stiffness k_n");
  s.number(p + ".ks", 1.0e4, 1e-6, 1e15, "N/m", what + ": shear stiffness k_s");
  s.number(p + ".mu", 0.5, 0.0, 100.0, "-", what + ": Coulomb friction coefficient");
  s.number(p + ".beta_n", 0.4, 0.0, 0.999, "-",
           what + ": normal critical damping ratio, c_n = 2 beta_n sqrt(m_eff k_n)");
  s.number(p + ".beta_s", 0.4, 0.0, 0.999, "-",
           what + ": shear critical damping ratio, c_s = 2 beta_s sqrt(m_eff k_s)");
  s.number(p + ".mu_roll", 0.0, 0.0, 100.0, "-",
           what + ": rolling-resistance coefficient mu_r (rrlinear, if rolling_resistance)");
}

ContactParams readContactSet(const config::Config& c, const std::string& p) {
  ContactParams k;
  k.kn = c.number(p + ".kn");
  k.ks = c.number(p + ".ks");
  k.mu = c.number(p + ".mu");
  k.betaN = c.number(p + ".beta_n");
  k.betaS = c.number(p + ".beta_s");
  k.muRoll = c.number(p + ".mu_roll");
  return k;
}

// List items are validated against their schema but defaults are not filled in: do it here.
double itemNumberOr(const YAML::Node& item, const std::string& f, double def) {
  return item[f] ? config::itemNumber(item, f) : def;
}
Vec3 itemVecOr(const YAML::Node& item, const std::string& f, const Vec3& def) {
  return item[f] ? toVec(config::itemVector3(item, f)) : def;
}

std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

void requireRange(double v, double lo, double hi, bool loOpen, const std::string& key,
                  const std::string& expected) {
  const bool ok = std::isfinite(v) && (loOpen ? v > lo : v >= lo) && v <= hi;
  if (!ok) throw configError("dem." + key + " = " + num(v) + ": expected " + expected);
}

void validateContactSet(const ContactParams& k, const std::string& p) {
  requireRange(k.kn, 0.0, 1e15, true, p + ".kn", "a stiffness > 0 N/m");
  requireRange(k.ks, 0.0, 1e15, true, p + ".ks", "a stiffness > 0 N/m");
  requireRange(k.mu, 0.0, 100.0, false, p + ".mu", "a friction coefficient in [0, 100]");
  requireRange(k.betaN, 0.0, 0.999, false, p + ".beta_n", "a damping ratio in [0, 0.999]");
  requireRange(k.betaS, 0.0, 0.999, false, p + ".beta_s", "a damping ratio in [0, 0.999]");
  requireRange(k.muRoll, 0.0, 100.0, false, p + ".mu_roll", "a coefficient in [0, 100]");
}

}  // namespace

void declareDemConfig(config::Schema& s) {
  s.vector3("gravity", std::array<double, 3>{0.0, 0.0, -9.81}, -1000.0, 1000.0, "m/s²",
            "gravitational acceleration");
  s.number("time_step", 0.0, 0.0, 1.0, "s",
           "DEM time step; 0 = automatic: safety_factor × critical time step (docs/dem.md)");
  s.number("safety_factor", 0.2, 1e-6, 1.0, "-", "factor applied to the critical time step");
  s.number("skin", 0.002, 1e-9, 10.0, "m",
           "Verlet skin: lists are rebuilt when a ball has moved skin/2");
  s.integer("threads", 1, 1, 1024, "OpenMP threads (results do not depend on it)");
  s.integer("seed", 1, 0, 9007199254740992L, "seed of random start velocities/orientations");
  s.number("max_overlap_ratio", 0.25, 1e-6, 1.0, "-",
           "overlap / radius above which a step counts as unstable (error)");
  s.integer("clump_resolution", 128, 4, 4096,
            "octree leaves per smallest ball radius for clump mass properties");
  s.choice("contact.model", std::string("linear"), contactModelNames(),
           "contact model (registry: ContactModelRegistry.cpp)");
  s.boolean("contact.rolling_resistance", false,
            "PFC rrlinear rolling resistance (k_r = k_s R², |M| ≤ mu_roll R F_n)");
  declareContactSet(s, "contact.stone", "stone–stone");
  declareContactSet(s, "contact.wall", "stone–wall");
  s.choice("scenario", std::string("particles"), scenarioNames(), "scene to build");

  config::Schema particle;
  particle.vector3("position", std::nullopt, -1e6, 1e6, "m", "centre");
  particle.number("radius", std::nullopt, 1e-9, 1e3, "m", "radius");
  particle.number("density", 2650.0, 1e-3, 1e6, "kg/m³", "density");
  particle.vector3("velocity", std::array<double, 3>{0.0, 0.0, 0.0}, -1e4, 1e4, "m/s",
                   "initial velocity");
  s.list("particles", particle, 0, 100000000, "spheres of scenario 'particles'");

  const LatticeBedSpec L;
  s.numberList("lattice_bed.counts", std::vector<double>{20, 20, 80}, 1, 1e6, 3, 3, "-",
               "lattice sites in x, y, z (integers)");
  s.vector3("lattice_bed.origin", std::array<double, 3>{L.origin.x(), L.origin.y(), L.origin.z()},
            -1e6, 1e6, "m", "first lattice site");
  s.vector3("lattice_bed.spacing",
            std::array<double, 3>{L.spacing.x(), L.spacing.y(), L.spacing.z()}, 1e-9, 1e6, "m",
            "distance between sites");
  s.number("lattice_bed.radius", L.radius, 1e-9, 1e3, "m", "sphere radius");
  s.number("lattice_bed.density", L.density, 1e-3, 1e6, "kg/m³", "body density");
  s.number("lattice_bed.jitter_velocity", L.jitterVelocity, 0.0, 1e4, "m/s",
           "start velocity: each component uniform in ±jitter/2");
  s.vector3("lattice_bed.box_lo", std::array<double, 3>{0.0, 0.0, 0.0}, -1e6, 1e6, "m",
            "box corner: side planes at x, y; floor at z");
  s.vector3("lattice_bed.box_hi", std::array<double, 3>{0.4, 0.4, 1.05}, -1e6, 1e6, "m",
            "opposite box corner (side planes at x, y; z unused, the top is open)");
  config::Schema ball;
  ball.vector3("centre", std::nullopt, -1e6, 1e6, "m", "ball centre in the clump frame");
  ball.number("radius", std::nullopt, 1e-9, 1e3, "m", "ball radius");
  s.list("lattice_bed.clump_balls", ball, 0, 100000,
         "if given, a clump of these balls at every site instead of a sphere");

  config::Schema plane;
  plane.vector3("point", std::nullopt, -1e6, 1e6, "m", "a point of the plane");
  plane.vector3("normal", std::nullopt, -1e6, 1e6, "-", "normal, pointing into the domain");
  s.list("walls.planes", plane, 0, 100000, "infinite plane walls");
  config::Schema polygon;
  polygon.numberList("vertices", std::nullopt, -1e6, 1e6, 9, 3000, "m",
                     "x0, y0, z0, x1, ... of a planar convex polygon (≥ 3 vertices)");
  s.list("walls.polygons", polygon, 0, 1000000, "finite convex polygon walls (e.g. triangles)");
#ifdef ARMORFLOW_DEM_HAS_REVETMENT
  config::Schema rev;
  declareRevetmentConfig(rev);
  s.merge(rev, "revetment");
#endif
}

DemSettings readDemSettings(const config::Config& c) {
  DemSettings s;
  s.gravity = toVec(c.vector3("gravity"));
  s.timeStep = c.number("time_step");
  s.safetyFactor = c.number("safety_factor");
  s.skin = c.number("skin");
  s.threads = static_cast<int>(c.integer("threads"));
  s.seed = static_cast<std::uint64_t>(c.integer("seed"));
  s.maxOverlapRatio = c.number("max_overlap_ratio");
  s.clumpResolution = static_cast<int>(c.integer("clump_resolution"));
  s.contactModel = c.string("contact.model");
  s.rollingResistance = c.boolean("contact.rolling_resistance");
  s.stone = readContactSet(c, "contact.stone");
  s.wall = readContactSet(c, "contact.wall");
  s.scenario = c.string("scenario");
  for (const auto& item : c.listItems("particles")) {
    SphereSpec p;
    p.position = toVec(config::itemVector3(item, "position"));
    p.radius = config::itemNumber(item, "radius");
    p.density = itemNumberOr(item, "density", p.density);
    p.velocity = itemVecOr(item, "velocity", p.velocity);
    s.particles.push_back(p);
  }
  LatticeBedSpec& L = s.latticeBed;
  const auto counts = c.numberList("lattice_bed.counts");
  for (std::size_t d = 0; d < 3; ++d) {
    if (counts[d] != std::floor(counts[d]))
      throw configError(c.where("lattice_bed.counts") + ": dem.lattice_bed.counts has " +
                        num(counts[d]) + ": expected whole numbers");
    L.counts[d] = static_cast<int>(counts[d]);
  }
  L.origin = toVec(c.vector3("lattice_bed.origin"));
  L.spacing = toVec(c.vector3("lattice_bed.spacing"));
  L.radius = c.number("lattice_bed.radius");
  L.density = c.number("lattice_bed.density");
  L.jitterVelocity = c.number("lattice_bed.jitter_velocity");
  L.boxLo = toVec(c.vector3("lattice_bed.box_lo"));
  L.boxHi = toVec(c.vector3("lattice_bed.box_hi"));
  for (const auto& item : c.listItems("lattice_bed.clump_balls"))
    L.clumpBalls.push_back(
        BallSpec{toVec(config::itemVector3(item, "centre")), config::itemNumber(item, "radius")});
  for (const auto& item : c.listItems("walls.planes"))
    s.planes.push_back(PlaneSpec{toVec(config::itemVector3(item, "point")),
                                 toVec(config::itemVector3(item, "normal"))});
  for (const auto& item : c.listItems("walls.polygons")) {
    const YAML::Node v = item["vertices"];
    if (!v || !v.IsSequence() || v.size() % 3 != 0 || v.size() < 9)
      throw configError(c.where("walls.polygons") +
                        ": dem.walls.polygons[].vertices needs 3 numbers per vertex, ≥ 3 vertices");
    PolygonSpec poly;
    const std::vector<double> xyz = config::itemNumberList(item, "vertices");  // read as validated
    for (std::size_t k = 0; k < xyz.size(); k += 3)
      poly.vertices.emplace_back(xyz[k], xyz[k + 1], xyz[k + 2]);
    s.polygons.push_back(std::move(poly));
  }
#ifdef ARMORFLOW_DEM_HAS_REVETMENT
  if (s.scenario == "revetment")
    s.customBuilder = readRevetmentConfig(c);  // reads its keys as "revetment.…"
#endif
  validateDemSettings(s);
  return s;
}

void validateDemSettings(const DemSettings& s) {
  {
    bool known = false;
    for (const auto& e : contactModelRegistry()) known = known || e.name == s.contactModel;
    if (!known) (void)makeContactModel(s.contactModel, s.stone, s.wall, false);  // throws
  }
  {
    bool known = false;
    for (const auto& e : scenarioRegistry()) known = known || e.name == s.scenario;
    if (!known) {
      std::string valid;
      for (const auto& n : scenarioNames()) valid += (valid.empty() ? "" : ", ") + n;
      throw configError("dem.scenario = '" + s.scenario + "': unknown scenario; valid: " + valid);
    }
  }
  validateContactSet(s.stone, "contact.stone");
  validateContactSet(s.wall, "contact.wall");
  requireRange(s.timeStep, 0.0, 1.0, false, "time_step", "a time step in [0, 1] s (0 = automatic)");
  requireRange(s.safetyFactor, 0.0, 1.0, true, "safety_factor", "a factor in (0, 1]");
  requireRange(s.skin, 0.0, 10.0, true, "skin", "a length > 0 m");
  requireRange(s.maxOverlapRatio, 0.0, 1.0, true, "max_overlap_ratio", "a ratio in (0, 1]");
  if (s.threads < 1)
    throw configError("dem.threads = " + std::to_string(s.threads) + ": expected at least 1");
  if (s.clumpResolution < 4)
    throw configError("dem.clump_resolution = " + std::to_string(s.clumpResolution) +
                      ": expected at least 4");
  if (!s.gravity.allFinite()) throw configError("dem.gravity: expected 3 finite numbers (m/s²)");
}

}  // namespace armorflow::dem
