#include "armorflow/analysis/CsvImport.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "armorflow/common/Error.hpp"

namespace armorflow::analysis {
namespace {

enum class Dim { Text, Number, Length, Velocity, Time, Dn50 };

struct ColumnSpec {
  const char* name;
  Dim dim;
  bool required;
};

// The columns of each kind (docs/measured-data.md). u/v/w and u_std/v_std/w_std are all-or-none.
const std::vector<ColumnSpec>& columnsOf(RecordKind k) {
  static const std::vector<ColumnSpec> probe{
      {"case", Dim::Text, true},        {"step", Dim::Number, true},
      {"probe", Dim::Text, true},       {"fm", Dim::Length, false},
      {"x", Dim::Length, true},         {"y", Dim::Length, true},
      {"z", Dim::Length, true},         {"u", Dim::Velocity, false},
      {"v", Dim::Velocity, false},      {"w", Dim::Velocity, false},
      {"speed", Dim::Velocity, false},  {"u_std", Dim::Velocity, false},
      {"v_std", Dim::Velocity, false},  {"w_std", Dim::Velocity, false},
      {"speed_std", Dim::Velocity, false}, {"uncertainty", Dim::Velocity, false}};
  static const std::vector<ColumnSpec> grid{{"case", Dim::Text, true}, {"step", Dim::Number, true},
                                            {"x", Dim::Length, true},  {"y", Dim::Length, true},
                                            {"dz", Dim::Length, true}};
  static const std::vector<ColumnSpec> count{
      {"case", Dim::Text, true},       {"step", Dim::Number, true},
      {"threshold", Dim::Dn50, true},  {"count", Dim::Number, true},
      {"dn50", Dim::Length, false},    {"uncertainty", Dim::Number, false}};
  static const std::vector<ColumnSpec> series{
      {"case", Dim::Text, true},     {"particle", Dim::Text, true}, {"time", Dim::Time, true},
      {"x", Dim::Length, true},      {"y", Dim::Length, true},      {"z", Dim::Length, true},
      {"u", Dim::Velocity, false},   {"v", Dim::Velocity, false},   {"w", Dim::Velocity, false},
      {"position_uncertainty", Dim::Length, false},
      {"velocity_uncertainty", Dim::Velocity, false}};
  switch (k) {
    case RecordKind::ProbeVelocity: return probe;
    case RecordKind::HeightDifference: return grid;
    case RecordKind::DisplacedCount: return count;
    case RecordKind::ParticleSeries: return series;
  }
  return probe;
}

// Accepted units and their factor to SI.
const std::vector<std::pair<std::string, double>>& unitsOf(Dim d) {
  static const std::vector<std::pair<std::string, double>> none{{"", 1}, {"-", 1}, {"1", 1}};
  static const std::vector<std::pair<std::string, double>> length{{"m", 1}, {"cm", 0.01}, {"mm", 0.001}};
  static const std::vector<std::pair<std::string, double>> velocity{
      {"m/s", 1}, {"cm/s", 0.01}, {"mm/s", 0.001}};
  static const std::vector<std::pair<std::string, double>> time{{"s", 1}, {"ms", 0.001}};
  static const std::vector<std::pair<std::string, double>> dn50{{"Dn50", 1}, {"dn50", 1}, {"Dn,50", 1}};
  switch (d) {
    case Dim::Text:
    case Dim::Number: return none;
    case Dim::Length: return length;
    case Dim::Velocity: return velocity;
    case Dim::Time: return time;
    case Dim::Dn50: return dn50;
  }
  return none;
}

std::string unitList(Dim d) {
  std::string s;
  for (const auto& [u, f] : unitsOf(d)) {
    (void)f;
    if (u.empty()) continue;
    s += (s.empty() ? "" : ", ") + u;
  }
  return s.empty() ? "none" : s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Splits one CSV line; fields may be quoted with "..." ("" inside for a quote).
std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(trim(cur));
  return out;
}

// "name [unit]" -> (name, unit); no brackets -> unit "".
std::pair<std::string, std::string> nameAndUnit(const std::string& text) {
  const auto open = text.find('[');
  if (open == std::string::npos) return {lower(trim(text)), ""};
  const auto close = text.find(']', open);
  const std::string unit = trim(text.substr(open + 1, close == std::string::npos ? std::string::npos
                                                                                 : close - open - 1));
  return {lower(trim(text.substr(0, open))), unit};
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

struct Column {
  const ColumnSpec* spec = nullptr;
  double factor = 1;
  std::string header;  // as written, for messages
};

class CsvFile {
 public:
  explicit CsvFile(std::string path) : path_(std::move(path)) {}
  // Appends the records of this file to `d` and their origins ("file:line") to `origins`.
  void read(MeasuredData& d, std::map<RecordKind, std::vector<std::string>>& origins);

 private:
  [[noreturn]] void refuse(std::size_t line, const std::string& what) const {
    throw configError(path_ + ":" + std::to_string(line) + ": " + what);
  }
  std::string where(std::size_t line, const Column& c) const {
    return path_ + ":" + std::to_string(line) + ": column '" + c.header + "'";
  }
  double number(std::size_t line, const Column& c, const std::string& text) const;
  void header(std::size_t line, const std::string& text);
  RecordKind kindFromColumns(std::size_t line, const std::vector<std::string>& names) const;

  std::string path_;
  std::optional<RecordKind> kind_;
  std::map<std::string, std::string> meta_;   // lower-case name -> value
  std::map<std::string, std::string> metaUnit_;
  std::map<std::string, std::size_t> metaLine_;
  std::vector<Column> columns_;
  std::map<std::string, std::size_t> index_;  // column name -> position
};

double CsvFile::number(std::size_t line, const Column& c, const std::string& text) const {
  if (text.empty()) throw configError(where(line, c) + ": empty value (expected a number)");
  const std::string l = lower(text);
  if (l == "nan" || l == "-nan" || l == "+nan")
    throw configError(where(line, c) + ": value '" + text +
                      "': NaN (a missing measurement is left out, not written as NaN)");
  double v = 0;
  std::size_t used = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size())
    throw configError(where(line, c) + ": value '" + text + "' is not a number");
  if (!std::isfinite(v)) throw configError(where(line, c) + ": value '" + text + "' is not finite");
  return v * c.factor;
}

RecordKind CsvFile::kindFromColumns(std::size_t line, const std::vector<std::string>& names) const {
  auto has = [&](const char* n) { return std::find(names.begin(), names.end(), n) != names.end(); };
  if (has("probe")) return RecordKind::ProbeVelocity;
  if (has("dz")) return RecordKind::HeightDifference;
  if (has("count") || has("threshold")) return RecordKind::DisplacedCount;
  if (has("particle") || has("time")) return RecordKind::ParticleSeries;
  refuse(line, "cannot tell the record kind from the columns (no 'probe', 'dz', 'count' or "
               "'particle' column); add a line '# kind: probe_velocities' (or height_differences, "
               "displaced_counts, particle_series)");
}

void CsvFile::header(std::size_t line, const std::string& text) {
  const auto fields = splitCsv(text);
  std::vector<std::string> names;
  for (const auto& f : fields) names.push_back(nameAndUnit(f).first);
  if (!kind_) kind_ = kindFromColumns(line, names);
  const auto& specs = columnsOf(*kind_);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const auto [name, unit] = nameAndUnit(fields[i]);
    const auto it = std::find_if(specs.begin(), specs.end(),
                                 [&](const ColumnSpec& s) { return name == s.name; });
    if (it == specs.end()) {
      std::string valid;
      for (const auto& s : specs) valid += (valid.empty() ? "" : ", ") + std::string(s.name);
      refuse(line, "unknown column '" + fields[i] + "' for " + kindName(*kind_) +
                       " (expected columns: " + valid + ")");
    }
    if (index_.count(name)) refuse(line, "column '" + name + "' appears twice");
    Column c;
    c.spec = &*it;
    c.header = fields[i];
    const auto& units = unitsOf(it->dim);
    const auto u = std::find_if(units.begin(), units.end(), [&](const auto& p) { return p.first == unit; });
    if (u == units.end())
      refuse(line, "column '" + fields[i] + "': wrong unit '" + unit + "' (expected " +
                       (it->dim == Dim::Text || it->dim == Dim::Number ? std::string("no unit")
                                                                       : unitList(it->dim)) +
                       ")");
    c.factor = u->second;
    index_[name] = columns_.size();
    columns_.push_back(c);
  }
  for (const auto& s : specs) {
    if (!s.required || index_.count(s.name)) continue;
    if (std::string(s.name) == "case" && meta_.count("case")) continue;
    refuse(line, std::string("missing column '") + s.name + "' (required for " + kindName(*kind_) + ")");
  }
  auto group = [&](std::initializer_list<const char*> g) {
    std::size_t n = 0;
    for (const char* c : g) n += index_.count(c);
    if (n != 0 && n != g.size()) {
      std::string names2;
      for (const char* c : g) names2 += (names2.empty() ? "" : ", ") + std::string(c);
      refuse(line, "missing column: the columns " + names2 + " go together (give all or none)");
    }
  };
  if (*kind_ == RecordKind::ProbeVelocity) {
    group({"u", "v", "w"});
    group({"u_std", "v_std", "w_std"});
    if (!index_.count("u") && !index_.count("speed"))
      refuse(line, "missing column: give the mean velocity components (u, v, w) and/or 'speed'");
  }
  if (*kind_ == RecordKind::ParticleSeries) group({"u", "v", "w"});
}

void CsvFile::read(MeasuredData& d, std::map<RecordKind, std::vector<std::string>>& origins) {
  std::ifstream in(path_);
  if (!in) throw ioError(path_ + ": cannot be opened (expected a CSV file)");
  std::string text;
  std::size_t lineNo = 0, headerLine = 0;
  bool haveHeader = false;
  // Rows as maps of column -> text, with their line numbers.
  std::vector<std::pair<std::size_t, std::vector<std::string>>> rows;
  while (std::getline(in, text)) {
    ++lineNo;
    const std::string t = trim(text);
    if (t.empty()) continue;
    if (t[0] == '#') {
      if (haveHeader) continue;
      const auto colon = t.find(':');
      if (colon == std::string::npos) continue;
      const auto [key, unit] = nameAndUnit(t.substr(1, colon - 1));
      const std::string value = trim(t.substr(colon + 1));
      meta_[key] = value;
      metaUnit_[key] = unit;
      metaLine_[key] = lineNo;
      if (key == "kind") {
        bool found = false;
        for (auto k : {RecordKind::ProbeVelocity, RecordKind::HeightDifference,
                       RecordKind::DisplacedCount, RecordKind::ParticleSeries})
          if (value == kindName(k)) {
            kind_ = k;
            found = true;
          }
        if (!found)
          refuse(lineNo, "kind '" + value + "' is unknown (expected probe_velocities, "
                         "height_differences, displaced_counts or particle_series)");
      }
      continue;
    }
    if (!haveHeader) {
      header(lineNo, t);
      headerLine = lineNo;
      haveHeader = true;
      continue;
    }
    auto fields = splitCsv(t);
    if (fields.size() != columns_.size())
      refuse(lineNo, std::to_string(fields.size()) + " fields, the header (line " +
                         std::to_string(headerLine) + ") has " + std::to_string(columns_.size()) +
                         " columns (shape mismatch)");
    rows.emplace_back(lineNo, std::move(fields));
  }
  if (!haveHeader) refuse(lineNo, "no header line (expected column names with units, e.g. 'x [m]')");
  if (rows.empty()) refuse(lineNo, "no data rows after the header");
  if (meta_.count("source") && d.source.empty()) d.source = meta_["source"];

  auto col = [&](const char* n) -> const Column* {
    const auto it = index_.find(n);
    return it == index_.end() ? nullptr : &columns_[it->second];
  };
  auto field = [&](const std::vector<std::string>& f, const char* n) -> const std::string& {
    return f[index_.at(n)];
  };
  auto text1 = [&](std::size_t line, const std::vector<std::string>& f, const char* n) {
    if (const Column* c = col(n)) {
      const auto& s = field(f, n);
      if (s.empty()) throw configError(where(line, *c) + ": empty value (expected a name)");
      return s;
    }
    return meta_.at(n);  // "case" from "# case: NAME"
  };
  auto num1 = [&](std::size_t line, const std::vector<std::string>& f, const char* n) {
    return number(line, *col(n), field(f, n));
  };
  auto opt = [&](std::size_t line, const std::vector<std::string>& f, const char* n) -> std::optional<double> {
    if (!col(n)) return std::nullopt;
    return num1(line, f, n);
  };
  auto integer = [&](std::size_t line, const std::vector<std::string>& f, const char* n) {
    const double v = num1(line, f, n);
    if (v != std::floor(v) || std::fabs(v) > 1e15)
      throw configError(where(line, *col(n)) + ": value '" + field(f, n) + "' is not an integer");
    return static_cast<long long>(v);
  };
  auto v3 = [&](std::size_t line, const std::vector<std::string>& f, const char* a, const char* b,
                const char* c) -> std::optional<V3> {
    if (!col(a)) return std::nullopt;
    return V3{num1(line, f, a), num1(line, f, b), num1(line, f, c)};
  };
  auto step = [&](std::size_t line, const std::vector<std::string>& f) {
    const long long s = integer(line, f, "step");
    if (s < 1 || s > 1000000)
      throw configError(where(line, *col("step")) + ": value '" + field(f, "step") +
                        "': flow step must be an integer >= 1");
    return static_cast<int>(s);
  };

  switch (*kind_) {
    case RecordKind::ProbeVelocity:
      for (const auto& [line, f] : rows) {
        ProbeVelocity r;
        r.caseName = text1(line, f, "case");
        r.step = step(line, f);
        r.probe = text1(line, f, "probe");
        r.flumeMetre = opt(line, f, "fm");
        r.position = {num1(line, f, "x"), num1(line, f, "y"), num1(line, f, "z")};
        r.meanVelocity = v3(line, f, "u", "v", "w");
        r.velocityFluctuation = v3(line, f, "u_std", "v_std", "w_std");
        r.meanSpeed = opt(line, f, "speed");
        r.speedFluctuation = opt(line, f, "speed_std");
        r.uncertainty = opt(line, f, "uncertainty");
        d.probes.push_back(std::move(r));
        origins[RecordKind::ProbeVelocity].push_back(path_ + ":" + std::to_string(line));
      }
      break;
    case RecordKind::DisplacedCount:
      for (const auto& [line, f] : rows) {
        DisplacedCount r;
        r.caseName = text1(line, f, "case");
        r.step = step(line, f);
        r.threshold = num1(line, f, "threshold");
        r.count = integer(line, f, "count");
        r.dn50 = opt(line, f, "dn50");
        r.uncertainty = opt(line, f, "uncertainty");
        d.counts.push_back(std::move(r));
        origins[RecordKind::DisplacedCount].push_back(path_ + ":" + std::to_string(line));
      }
      break;
    case RecordKind::HeightDifference: {
      if (!meta_.count("spacing"))
        refuse(headerLine, "height differences need the grid spacing: add a line '# spacing [m]: 0.005'");
      const std::size_t sl = metaLine_["spacing"];
      Column sc{nullptr, 1, "# spacing"};
      const auto& lu = unitsOf(Dim::Length);
      const auto u = std::find_if(lu.begin(), lu.end(), [&](const auto& p) { return p.first == metaUnit_["spacing"]; });
      if (u == lu.end())
        refuse(sl, "# spacing: wrong unit '" + metaUnit_["spacing"] + "' (expected " + unitList(Dim::Length) + ")");
      sc.factor = u->second;
      const double spacing = number(sl, sc, meta_["spacing"]);
      if (spacing <= 0) refuse(sl, "# spacing: value " + num(spacing) + " m: grid spacing must be > 0");
      std::optional<double> unc;
      if (meta_.count("uncertainty")) {
        const auto uu = std::find_if(lu.begin(), lu.end(), [&](const auto& p) { return p.first == metaUnit_["uncertainty"]; });
        if (uu == lu.end())
          refuse(metaLine_["uncertainty"], "# uncertainty: wrong unit '" + metaUnit_["uncertainty"] +
                                               "' (expected " + unitList(Dim::Length) + ")");
        Column ucol{nullptr, uu->second, "# uncertainty"};
        unc = number(metaLine_["uncertainty"], ucol, meta_["uncertainty"]);
      }
      struct Pt { std::size_t line; double x, y, dz; };
      std::map<std::pair<std::string, int>, std::vector<Pt>> grids;
      for (const auto& [line, f] : rows)
        grids[{text1(line, f, "case"), step(line, f)}].push_back(
            {line, num1(line, f, "x"), num1(line, f, "y"), num1(line, f, "dz")});
      for (auto& [key, pts] : grids) {
        HeightDifferenceGrid g;
        g.caseName = key.first;
        g.step = key.second;
        g.spacing = spacing;
        g.uncertainty = unc;
        g.x0 = pts[0].x;
        g.y0 = pts[0].y;
        for (const auto& p : pts) {
          g.x0 = std::min(g.x0, p.x);
          g.y0 = std::min(g.y0, p.y);
        }
        std::vector<std::pair<long long, long long>> ij;
        long long mi = 0, mj = 0;
        for (const auto& p : pts) {
          const double fi = (p.x - g.x0) / spacing, fj = (p.y - g.y0) / spacing;
          const double ri = std::round(fi), rj = std::round(fj);
          if (std::fabs(fi - ri) > 1e-6 || std::fabs(fj - rj) > 1e-6)
            refuse(p.line, "point (" + num(p.x) + ", " + num(p.y) + ") m is not on the grid of spacing " +
                               num(spacing) + " m from (" + num(g.x0) + ", " + num(g.y0) + ") m");
          ij.emplace_back(static_cast<long long>(ri), static_cast<long long>(rj));
          mi = std::max(mi, ij.back().first);
          mj = std::max(mj, ij.back().second);
        }
        if (static_cast<double>(mi + 1) * static_cast<double>(mj + 1) > 1e8)
          refuse(pts[0].line, "the grid of case '" + g.caseName + "' step " + std::to_string(g.step) +
                                  " would have more than 1e8 points (wrong spacing or units?)");
        g.nx = static_cast<std::size_t>(mi + 1);
        g.ny = static_cast<std::size_t>(mj + 1);
        g.values.assign(g.nx * g.ny, std::nan(""));
        for (std::size_t k = 0; k < pts.size(); ++k) {
          const std::size_t idx = static_cast<std::size_t>(ij[k].second) * g.nx + static_cast<std::size_t>(ij[k].first);
          if (!std::isnan(g.values[idx]))
            refuse(pts[k].line, "point (" + num(pts[k].x) + ", " + num(pts[k].y) +
                                    ") m given twice for case '" + g.caseName + "' step " +
                                    std::to_string(g.step) + " (duplicate record)");
          g.values[idx] = pts[k].dz;
        }
        origins[RecordKind::HeightDifference].push_back(path_ + ":" + std::to_string(pts[0].line) +
                                                        " (grid of case '" + g.caseName + "', step " +
                                                        std::to_string(g.step) + ")");
        d.heightDifferences.push_back(std::move(g));
      }
      break;
    }
    case RecordKind::ParticleSeries: {
      std::map<std::pair<std::string, std::string>, std::size_t> which;
      std::vector<std::size_t> firstLine;
      for (const auto& [line, f] : rows) {
        const std::pair<std::string, std::string> key{text1(line, f, "case"), text1(line, f, "particle")};
        auto it = which.find(key);
        if (it == which.end()) {
          it = which.emplace(key, d.particles.size()).first;
          ParticleSeries s;
          s.caseName = key.first;
          s.particle = key.second;
          d.particles.push_back(std::move(s));
          origins[RecordKind::ParticleSeries].push_back(path_ + ":" + std::to_string(line) +
                                                        " (series of case '" + key.first +
                                                        "', particle '" + key.second + "')");
        }
        auto& s = d.particles[it->second];
        const double t = num1(line, f, "time");
        if (!s.time.empty() && !(t > s.time.back()))
          throw configError(where(line, *col("time")) + ": value " + num(t) + " s after " +
                            num(s.time.back()) + " s: non-monotonic time (expected strictly "
                            "increasing within the series of particle '" + s.particle + "')");
        s.time.push_back(t);
        s.position.push_back({num1(line, f, "x"), num1(line, f, "y"), num1(line, f, "z")});
        if (auto v = v3(line, f, "u", "v", "w")) s.velocity.push_back(*v);
        for (auto [name, target] : {std::pair<const char*, std::optional<double>*>{"position_uncertainty", &s.positionUncertainty},
                                    {"velocity_uncertainty", &s.velocityUncertainty}}) {
          const auto u = opt(line, f, name);
          if (!u) continue;
          if (target->has_value() && **target != *u)
            throw configError(where(line, *col(name)) + ": value " + num(*u) +
                              " differs from the earlier " + num(**target) +
                              " of the same series (one uncertainty per series)");
          *target = *u;
        }
      }
      break;
    }
  }
}

}  // namespace

MeasuredData importCsv(const std::vector<std::string>& paths) {
  MeasuredData d;
  std::map<RecordKind, std::vector<std::string>> origins;
  for (const auto& p : paths) CsvFile(p).read(d, origins);
  validate(d, [&](RecordKind k, std::size_t row, const std::string& field) {
    return origins[k].at(row) + (field.empty() ? "" : " (" + field + ")");
  });
  return d;
}

}  // namespace armorflow::analysis
