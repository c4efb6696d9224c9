#include "armorflow/analysis/ModelExtensions.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

namespace armorflow::analysis {
namespace {

const std::vector<RecordKind> kAllKinds{RecordKind::ProbeVelocity, RecordKind::HeightDifference,
                                        RecordKind::DisplacedCount, RecordKind::ParticleSeries};

config::Schema schemaOf(const config::Document& doc) {
  const YAML::Node solver = doc.at("services.cfd.solver");
  return coupling::runSchema(solver && solver.IsScalar() ? solver.Scalar() : "armorflow");
}

// The text value of a (choice or string or boolean) key, else the schema default, else "".
std::string textOf(const config::Document& doc, const config::Schema& schema,
                   const std::string& key) {
  const YAML::Node n = doc.at(key);
  if (n && n.IsScalar()) return n.Scalar();
  const config::KeySpec* s = schema.find(key);
  if (s && s->def && s->def.IsScalar()) return s->def.Scalar();
  return "";
}

bool flagOf(const config::Document& doc, const config::Schema& schema, const std::string& key) {
  const std::string t = textOf(doc, schema, key);
  return t == "true" || t == "True" || t == "yes" || t == "on";
}

double numberOr(const config::Document& doc, const std::string& key, double fallback) {
  try {
    return valueOf(doc, key);
  } catch (const Error&) {
    return fallback;
  }
}

config::Document copyOf(const config::Document& base) {
  return config::Document::fromString(base.dump(), base.file());
}

config::Document withSettings(const config::Document& base,
                              const std::vector<std::pair<std::string, YAML::Node>>& settings) {
  config::Document d = copyOf(base);
  for (const auto& [k, v] : settings) d.set(k, YAML::Clone(v));
  return d;
}

YAML::Node scalar(const std::string& text) { return YAML::Node(text); }
YAML::Node number(double v) { return YAML::Node(exactText(v)); }

std::vector<double> numbers(const YAML::Node& n) {
  std::vector<double> v;
  if (n && n.IsSequence())
    for (const auto& x : n) v.push_back(x.as<double>());
  return v;
}

// Why candidates that act on stones cannot act: "" when the config has stones. Only the
// 'particles' scenario can hold none (lattice beds and revetments always build some).
std::string withoutStones(const config::Document& base, const config::Schema& schema) {
  if (textOf(base, schema, "dem.scenario") != "particles") return "";
  const YAML::Node ps = base.at("dem.particles");
  if (ps && ps.IsSequence() && ps.size() > 0) return "";
  return "acts on stones and the config has none (dem.particles is empty)";
}

// A fixed-parameter switch: set `settings`, no parameter.
Candidate switchCandidate(std::string name, std::string family, std::string summary,
                          std::vector<std::pair<std::string, YAML::Node>> settings) {
  Candidate c;
  c.name = std::move(name);
  c.family = std::move(family);
  c.summary = std::move(summary);
  for (const auto& [k, v] : settings) c.keys.push_back(k);
  c.cause = c.keys.front();
  c.affects = kAllKinds;
  c.apply = [settings](const config::Document& base, double) {
    return withSettings(base, settings);
  };
  return c;
}

// ---------------------------------------------------------------- the families

std::vector<Candidate> dragFactor(const config::Document& base) {
  const std::string key = "coupling.forces.drag.correction_factor";
  const double f = numberOr(base, key, 1.0);
  Candidate c;
  c.name = "drag_factor";
  c.family = c.name;
  c.summary =
      "drag (and turbulent drag) times a factor: a drag law that is off by a constant "
      "(docs/forces.md)";
  c.keys = {key};
  c.cause = key;
  c.affects = kAllKinds;
  ExtensionParameter p;
  p.key = key;
  p.unit = "-";
  p.lower = std::max(0.01, f / 4);
  p.upper = std::min(100.0, 4 * f);
  p.neutral = f;
  p.start = 1.25 * f;
  c.parameter = p;
  if (!(f > 0)) c.notApplicable = "the configured drag correction factor is 0 (no drag to scale)";
  if (const std::string why = withoutStones(base, schemaOf(base)); !why.empty())
    c.notApplicable = why;
  c.apply = [key](const config::Document& b, double v) { return withValues(b, {key}, {v}); };
  return {c};
}

std::vector<Candidate> dragLaws(const config::Document& base) {
  const auto schema = schemaOf(base);
  const std::string key = "coupling.forces.drag.law";
  const std::string now = textOf(base, schema, key);
  std::vector<Candidate> out;
  const config::KeySpec* spec = schema.find(key);
  if (!spec) return out;
  const std::string why = withoutStones(base, schema);
  for (const auto& law : spec->choices) {
    if (law == now) continue;
    out.push_back(
        switchCandidate("drag_law=" + law, "drag_law",
                        "the " + law + " drag correlation instead of " + now + " (docs/forces.md)",
                        {{key, scalar(law)}}));
    out.back().notApplicable = why;
  }
  return out;
}

std::vector<Candidate> turbulence(const config::Document& base) {
  const auto schema = schemaOf(base);
  const std::string key = "cfd.turbulence.model";
  std::vector<Candidate> out;
  const config::KeySpec* spec = schema.find(key);
  if (!spec) return out;  // an external CFD: its section is not ours to change
  const std::string now = textOf(base, schema, key);
  for (const auto& m : spec->choices) {
    if (m == now) continue;
    out.push_back(
        switchCandidate("turbulence=" + m, "turbulence",
                        "the " + m + " turbulence closure instead of " + now + " (docs/cfd.md)",
                        {{key, scalar(m)}}));
  }
  return out;
}

std::vector<Candidate> roughness(const config::Document& base) {
  const auto schema = schemaOf(base);
  std::vector<Candidate> out;
  if (!schema.find("cfd.turbulence.model")) return out;
  const std::string closure = textOf(base, schema, "cfd.turbulence.model");
  const auto spacing = numbers(base.at("grid.spacing"));
  const auto counts = numbers(base.at("grid.counts"));
  const std::array<const char*, 6> faces{"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const std::size_t axis = f / 2;
    if (axis == 2 && counts.size() == 3 && counts[2] == 1) continue;  // 2D: no z faces
    const std::string face = faces[f];
    const std::string type = textOf(base, schema, "cfd.boundary." + face + ".type");
    if (type != "wall") continue;
    const std::string key = "cfd.boundary." + face + ".roughness";
    const double ks = numberOr(base, key, 0.0);
    const double h = spacing.size() == 3 ? spacing[axis] : 0.05;
    Candidate c;
    c.name = "roughness." + face;
    c.family = "roughness";
    c.summary = "rough-wall law on the " + face +
                " wall: u* = kappa U_P / ln(y_P / z0), z0 = ks/30 (docs/cfd.md)";
    c.keys = {key};
    c.cause = key;
    c.affects = kAllKinds;
    ExtensionParameter p;
    p.key = key;
    p.unit = "m";
    if (ks > 0) {  // already rough: the baseline is the fit's start value
      p.lower = ks / 10;
      p.upper = std::min(10.0, 10 * ks);
      p.neutral = ks;
      p.start = 2 * ks;
    } else {  // smooth (ks = 0) is its own law, not the limit ks -> 0 of the rough one
      p.lower = h / 100;
      p.upper = 2 * h;
      p.start = h / 5;
      p.step = h / 5;
    }
    c.parameter = p;
    if (closure == "laminar")
      c.notApplicable =
          "wall functions act only with a turbulence closure (cfd.turbulence.model is laminar)";
    c.apply = [key](const config::Document& b, double v) { return withValues(b, {key}, {v}); };
    out.push_back(std::move(c));
  }
  return out;
}

// A lift family: `<family>.enabled` and `.coefficient` under coupling.forces; the coefficient's
// schema default is the force law itself (one place defines it: the force settings).
std::vector<Candidate> liftFamily(const config::Document& base, const std::string& family,
                                  const std::string& summary) {
  const auto schema = schemaOf(base);
  const std::string on = "coupling.forces." + family + ".enabled",
                    key = "coupling.forces." + family + ".coefficient";
  const config::KeySpec* spec = schema.find(key);
  if (!spec || !spec->def || !spec->def.IsScalar())
    throw Error(ExitCode::Internal, "diagnosis: the schema has no default for " + key);
  const double law = spec->def.as<double>();
  Candidate c;
  c.name = family;
  c.family = c.name;
  c.summary = summary;
  c.keys = {on, key};
  c.cause = key;
  c.affects = kAllKinds;
  ExtensionParameter p;
  p.key = key;
  p.unit = "-";
  p.lower = 0;
  if (flagOf(base, schema, on)) {
    const double cl = numberOr(base, key, law);
    p.upper = std::min(10.0, std::max(4.0 * law, 2 * cl));
    p.neutral = cl;
    p.start = cl + 0.5 * law;
  } else {
    p.upper = 4 * law;
    p.neutral = 0;  // enabled with C_L = 0 is the baseline
    p.start = law;  // the law itself
  }
  c.parameter = p;
  c.notApplicable = withoutStones(base, schema);
  c.apply = [on, key](const config::Document& b, double v) {
    config::Document d = withValues(b, {key}, {v});
    d.set(on, scalar("true"));
    return d;
  };
  return {c};
}

std::vector<Candidate> lift(const config::Document& base) {
  return liftFamily(base, "lift",
                    "Saffman (1965) / Mei (1992) shear lift on the stones times C_L "
                    "(docs/forces.md)");
}

std::vector<Candidate> bedLift(const config::Document& base) {
  return liftFamily(base, "bed_lift",
                    "Wiberg & Smith (1985) high-Re lift 1/2 rho C_L A (u_T^2 - u_B^2) on the "
                    "stones (docs/forces.md)");
}

std::vector<Candidate> addedMass(const config::Document& base) {
  const auto schema = schemaOf(base);
  const std::string on = "coupling.forces.added_mass.enabled",
                    key = "coupling.forces.added_mass.coefficient";
  Candidate c;
  c.name = "added_mass";
  c.family = c.name;
  c.summary =
      "added mass C_m rho V (Du/Dt - dv/dt) (Auton, Hunt & Prud'homme 1988; docs/forces.md)";
  c.keys = {on, key};
  c.cause = key;
  c.affects = kAllKinds;
  ExtensionParameter p;
  p.key = key;
  p.unit = "-";
  if (flagOf(base, schema, on)) {
    const double cm = numberOr(base, key, 0.5);
    p.lower = 0;
    p.upper = std::min(5.0, std::max(2.0, 2 * cm));
    p.neutral = cm;
    p.start = cm + 0.25;
  } else {
    p.lower = 0;
    p.upper = 2;
    p.neutral = 0;  // enabled with C_m = 0 is the baseline
    p.start = 0.5;
  }
  c.parameter = p;
  c.notApplicable = withoutStones(base, schema);
  c.apply = [on, key](const config::Document& b, double v) {
    config::Document d = withValues(b, {key}, {v});
    d.set(on, scalar("true"));
    return d;
  };
  return {c};
}

std::vector<Candidate> history(const config::Document& base) {
  const auto schema = schemaOf(base);
  const std::string key = "coupling.forces.history.enabled";
  if (flagOf(base, schema, key)) return {};
  Candidate c = switchCandidate(
      "history", "history",
      "Basset history force over coupling.forces.history.window (Basset 1888; Maxey & Riley 1983)",
      {{key, scalar("true")}});
  c.notApplicable = withoutStones(base, schema);
  return {c};
}

std::vector<Candidate> wallCorrection(const config::Document& base) {
  const auto schema = schemaOf(base);
  const std::string key = "coupling.forces.wall_correction.enabled",
                    walls = "coupling.forces.wall_correction.walls";
  if (flagOf(base, schema, key)) return {};
  YAML::Node list = YAML::Clone(base.at(walls));
  std::string from = walls;
  if (!list || !list.IsSequence() || list.size() == 0) {
    list = YAML::Node(YAML::NodeType::Sequence);
    const YAML::Node planes = base.at("dem.walls.planes");
    if (planes && planes.IsSequence())
      for (const auto& pl : planes) {
        YAML::Node w;
        w["point"] = YAML::Clone(pl["point"]);
        w["normal"] = YAML::Clone(pl["normal"]);
        list.push_back(w);
      }
    from = "dem.walls.planes";
  }
  Candidate c = switchCandidate(
      "wall_correction", "wall_correction",
      "Faxen (1923) / Brenner (1961) drag factors for the nearest wall (walls from " + from + ")",
      {{key, scalar("true")}, {walls, list}});
  if (const std::string why = withoutStones(base, schema); !why.empty())
    c.notApplicable = why;
  else if (list.size() == 0)
    c.notApplicable =
        "no plane walls (coupling.forces.wall_correction.walls and dem.walls.planes are empty)";
  else if (list.size() > 64)
    c.notApplicable =
        "more than 64 plane walls (the schema's limit of coupling.forces.wall_correction.walls)";
  return {c};
}

std::vector<Candidate> rollingResistance(const config::Document& base) {
  const auto schema = schemaOf(base);
  const std::string on = "dem.contact.rolling_resistance", stone = "dem.contact.stone.mu_roll",
                    wall = "dem.contact.wall.mu_roll";
  Candidate c;
  c.name = "rolling_resistance";
  c.family = c.name;
  c.summary =
      "PFC rrlinear rolling resistance, |M| <= mu_roll R F_n, on stone-stone and stone-wall "
      "contacts (docs/dem.md)";
  c.keys = {on, stone, wall};
  c.cause = stone;
  c.affects = kAllKinds;
  ExtensionParameter p;
  p.key = stone;
  p.unit = "-";
  p.lower = 0;
  if (flagOf(base, schema, on)) {
    const double mr = numberOr(base, stone, 0.0);
    p.upper = std::max(0.5, 2 * mr);
    p.neutral = mr;
    p.start = mr + 0.1;
  } else {
    p.upper = 0.5;
    p.neutral = 0;  // enabled with mu_roll = 0: no rolling moment, the baseline
    p.start = 0.1;
  }
  c.parameter = p;
  c.notApplicable = withoutStones(base, schema);
  c.apply = [on, stone, wall](const config::Document& b, double v) {
    config::Document d = withValues(b, {stone, wall}, {v, v});
    d.set(on, scalar("true"));
    return d;
  };
  return {c};
}

std::vector<Candidate> turbulentDispersion(const config::Document& base) {
  const auto schema = schemaOf(base);
  const std::string on = "coupling.forces.turbulent_dispersion.enabled",
                    key = "coupling.forces.turbulent_dispersion.correlation_time";
  if (flagOf(base, schema, on)) return {};
  Candidate c;
  c.name = "turbulent_dispersion";
  c.family = c.name;
  c.summary =
      "drag of turbulent fluctuations u' = sqrt(2k/3) z, z an Ornstein-Uhlenbeck process of time "
      "scale T_L "
      "(Gosman & Ioannides 1983)";
  c.keys = {on, key};
  c.cause = key;
  c.affects = kAllKinds;
  ExtensionParameter p;
  p.key = key;
  p.unit = "s";
  p.lower = 0.005;
  p.upper = 0.5;
  p.start = std::clamp(numberOr(base, key, 0.05), p.lower, p.upper / 2);
  p.step = p.start;
  c.parameter = p;
  const std::string closure =
      schema.find("cfd.turbulence.model") ? textOf(base, schema, "cfd.turbulence.model") : "";
  if (const std::string why = withoutStones(base, schema); !why.empty())
    c.notApplicable = why;
  else if (closure == "laminar" || closure.empty())
    c.notApplicable =
        "needs the turbulent kinetic energy k of a turbulence closure (cfd.turbulence.model is " +
        (closure.empty() ? std::string("not ArmorFlow's") : closure) + ")";
  c.apply = [on, key](const config::Document& b, double v) {
    config::Document d = withValues(b, {key}, {v});
    d.set(on, scalar("true"));
    return d;
  };
  return {c};
}

std::vector<Candidate> stoneDensity(const config::Document& base) {
  const auto schema = schemaOf(base);
  const std::string scenario = textOf(base, schema, "dem.scenario");
  Candidate c;
  c.name = "stone_density";
  c.family = c.name;
  c.summary =
      "another stone density (the flume's andesite: 2300-2650 kg/m3; the paper modelled both)";
  c.affects = kAllKinds;
  ExtensionParameter p;
  p.unit = "kg/m^3";
  double rho = 0, lo = 1e-3, hi = 1e6;
  if (scenario == "particles") {
    p.key = "dem.particles[].density";
    const YAML::Node ps = base.at("dem.particles");
    std::vector<double> all;
    if (ps && ps.IsSequence())
      for (const auto& it : ps) all.push_back(it["density"] ? it["density"].as<double>() : 2650.0);
    if (all.empty()) {
      c.notApplicable = withoutStones(base, schema);
    } else if (std::any_of(all.begin(), all.end(), [&](double v) { return v != all.front(); })) {
      c.notApplicable =
          "the particles of dem.particles have different densities (one parameter cannot scale "
          "them)";
    }
    rho = all.empty() ? 2650.0 : all.front();
    c.apply = [](const config::Document& b, double v) {
      config::Document d = copyOf(b);
      YAML::Node list = YAML::Clone(b.at("dem.particles"));
      for (std::size_t i = 0; i < list.size(); ++i) list[i]["density"] = number(v);
      d.set("dem.particles", list);
      return d;
    };
  } else if (scenario == "revetment" || scenario == "lattice_bed") {
    p.key = "dem." + scenario + ".density";
    rho = numberOr(base, p.key, 2650.0);
    if (const config::KeySpec* s = schema.find(p.key)) {
      lo = s->min;
      hi = s->max;
    }
    const std::string key = p.key;
    c.apply = [key](const config::Document& b, double v) { return withValues(b, {key}, {v}); };
  } else {
    p.key = "dem.scenario";
    c.notApplicable = "scenario '" + scenario + "' has no single density key";
    c.apply = [](const config::Document& b, double) { return copyOf(b); };
  }
  c.keys = {p.key};
  c.cause = p.key;
  p.lower = std::max(lo, 0.75 * rho);
  p.upper = std::min(hi, 1.25 * rho);
  p.neutral = rho;
  p.start = std::clamp(0.9 * rho, p.lower, p.upper);
  c.parameter = p;
  return {c};
}

bool isProbeMean(Quantity q) { return q == Quantity::MeanSpeed || q == Quantity::MeanVelocity; }

std::vector<Candidate> instrumentGain(const config::Document&) {
  Candidate c;
  c.name = "instrument_gain";
  c.family = c.name;
  c.kind = ExtensionKind::Instrument;
  c.summary =
      "a calibration error of the velocity probes: measured = (1 + b) x true mean velocity (speed "
      "and components)";
  c.cause = "instrument_gain";
  c.affects = {RecordKind::ProbeVelocity};
  ExtensionParameter p;
  p.key = "instrument gain b";
  p.unit = "-";
  p.lower = -0.3;
  p.upper = 0.3;
  p.neutral = 0;
  p.start = 0.05;
  c.parameter = p;
  c.transform = [](Quantity q, double s, double b) { return isProbeMean(q) ? (1 + b) * s : s; };
  return {c};
}

std::vector<Candidate> instrumentOffset(const config::Document&) {
  Candidate c;
  c.name = "instrument_offset";
  c.family = c.name;
  c.kind = ExtensionKind::Instrument;
  c.summary = "a zero offset of the velocity probes: measured mean speed = true mean speed + b";
  c.cause = "instrument_offset";
  c.affects = {RecordKind::ProbeVelocity};
  ExtensionParameter p;
  p.key = "instrument offset b";
  p.unit = "m/s";
  p.lower = -0.5;
  p.upper = 0.5;
  p.neutral = 0;
  p.start = 0.025;
  c.parameter = p;
  c.transform = [](Quantity q, double s, double b) { return q == Quantity::MeanSpeed ? s + b : s; };
  return {c};
}

}  // namespace

bool Candidate::affectsKind(RecordKind k) const {
  return std::find(affects.begin(), affects.end(), k) != affects.end();
}

const std::vector<ExtensionFamily>& extensionRegistry() {
  static const std::vector<ExtensionFamily> r{
      {"drag_factor", "coupling.forces.drag.correction_factor",
       "factor f in [f0/4, 4 f0], f0 (config) = baseline",
       "all (stones directly, probes through the two-way coupling)",
       "the configured drag law times f (docs/forces.md)", dragFactor},
      {"drag_law", "coupling.forces.drag.law", "none (switch), one candidate per other law", "all",
       "stokes, schiller_naumann, di_felice, ergun, wen_yu, gidaspow, huilin_gidaspow "
       "(docs/forces.md)",
       dragLaws},
      {"turbulence", "cfd.turbulence.model", "none (switch), one candidate per other closure",
       "all",
       "laminar, mixing-length (Prandtl; rough-wall functions), k-epsilon (Launder & Spalding "
       "1974) (docs/cfd.md)",
       turbulence},
      {"roughness", "cfd.boundary.<face>.roughness",
       "ks in [h/100, 2h] m (h: cell size normal to the wall); "
       "ks0 > 0: [ks0/10, 10 ks0], ks0 = baseline",
       "all; needs a turbulence closure",
       "rough-wall functions u* = kappa U_P / ln(y_P/z0), z0 = ks/30, one candidate per wall face "
       "(docs/cfd.md)",
       roughness},
      {"lift", "coupling.forces.lift.enabled, .coefficient", "C_L in [0, 4], 0 = baseline",
       "stones (probes through the coupling)",
       "Saffman (1965) shear lift with Mei's (1992) correction, times C_L (docs/forces.md)", lift},
      {"bed_lift", "coupling.forces.bed_lift.enabled, .coefficient",
       "C_L in [0, 0.8], 0 = baseline", "stones (probes through the coupling)",
       "Wiberg & Smith (1985) high-Re lift from the shear across a stone, C_L of Chepil (1958) "
       "the law (docs/forces.md)",
       bedLift},
      {"added_mass", "coupling.forces.added_mass.enabled, .coefficient",
       "C_m in [0, 2], 0 = baseline", "stones (probes through the coupling)",
       "C_m rho V (Du/Dt - dv/dt) (Auton et al. 1988) (docs/forces.md)", addedMass},
      {"history", "coupling.forces.history.enabled", "none (switch)",
       "stones (probes through the coupling)",
       "Basset (1888) history force, window coupling.forces.history.window (docs/forces.md)",
       history},
      {"wall_correction", "coupling.forces.wall_correction.enabled, .walls", "none (switch)",
       "stones (probes through the coupling); needs plane walls (config's, else dem.walls.planes)",
       "Faxen (1923) parallel and Brenner (1961) normal drag factors of the nearest wall "
       "(docs/forces.md)",
       wallCorrection},
      {"rolling_resistance",
       "dem.contact.rolling_resistance, dem.contact.stone.mu_roll, dem.contact.wall.mu_roll",
       "mu_roll in [0, 0.5] (both contact kinds), 0 = baseline",
       "stones in contact (probes through the coupling)",
       "PFC rrlinear rolling resistance |M| <= mu_roll R F_n (docs/dem.md)", rollingResistance},
      {"turbulent_dispersion", "coupling.forces.turbulent_dispersion.enabled, .correlation_time",
       "T_L in [0.005, 0.5] s (switch with a parameter)",
       "stones; needs k from a turbulence closure",
       "drag of u' = sqrt(2k/3) z, z Ornstein-Uhlenbeck (Gosman & Ioannides 1983) (docs/forces.md)",
       turbulentDispersion},
      {"stone_density", "dem.particles[].density, dem.revetment.density or dem.lattice_bed.density",
       "rho in [0.75 rho0, 1.25 rho0] kg/m^3, rho0 (config) = baseline",
       "stones (probes through the coupling)", "another stone density (flume: 2300-2650 kg/m^3)",
       stoneDensity},
      {"instrument_gain", "none (no run)", "b in [-0.3, 0.3], 0 = baseline",
       "probe mean speeds and components",
       "non-physical: measured = (1 + b) simulated, a probe calibration error", instrumentGain},
      {"instrument_offset", "none (no run)", "b in [-0.5, 0.5] m/s, 0 = baseline",
       "probe mean speeds", "non-physical: measured = simulated + b, a probe zero offset",
       instrumentOffset},
  };
  return r;
}

std::vector<Candidate> candidatesFor(const config::Document& base) {
  std::vector<Candidate> out;
  for (const auto& f : extensionRegistry()) {
    auto cs = f.expand(base);
    for (auto& c : cs) out.push_back(std::move(c));
  }
  return out;
}

const Candidate* findCandidate(const std::vector<Candidate>& all, const std::string& name) {
  for (const auto& c : all)
    if (c.name == name) return &c;
  return nullptr;
}

std::string candidateNames(const std::vector<Candidate>& all) {
  std::string s;
  for (const auto& c : all) s += (s.empty() ? "" : ", ") + c.name;
  return s;
}

std::string catalogueMarkdown() {
  std::ostringstream o;
  o << "| family | config keys it sets | parameter | acts on | what |\n|---|---|---|---|---|\n";
  for (const auto& f : extensionRegistry())
    o << "| `" << f.name << "` | " << f.keys << " | " << f.parameter << " | " << f.affects << " | "
      << f.doc << " |\n";
  return o.str();
}

}  // namespace armorflow::analysis
