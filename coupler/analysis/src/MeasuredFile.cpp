#include "armorflow/analysis/MeasuredFile.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "H5.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::analysis {
namespace {
namespace fs = std::filesystem;
using h5::Id;

// ---------------------------------------------------------------------------------- writing
// Optional columns are all-or-none within one kind: a file column cannot have holes.
template <class Row, class Has>
bool column(const std::vector<Row>& rows, Has has, const char* kind, const char* name) {
  std::size_t with = 0;
  for (const auto& r : rows) with += has(r) ? 1 : 0;
  if (with != 0 && with != rows.size())
    throw configError(std::string(kind) + ": " + std::to_string(with) + " of " +
                      std::to_string(rows.size()) + " records have '" + name +
                      "' and the others not (a column is given for all records of a kind or for "
                      "none; split them into separate files)");
  return with != 0;
}

std::vector<double> flat(const std::vector<V3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const auto& a : v) out.insert(out.end(), a.begin(), a.end());
  return out;
}

void writeProbes(hid_t root, const std::vector<ProbeVelocity>& rows) {
  if (rows.empty()) return;
  Id g = h5::createGroup(root, "probe_velocities");
  h5::writeAttr(g.get(), "kind", std::string("probe velocities: one row per case, flow step and probe"));
  const hsize_t n = rows.size();
  std::vector<std::string> cases, probes;
  std::vector<long long> steps;
  std::vector<V3> pos;
  for (const auto& r : rows) {
    cases.push_back(r.caseName);
    probes.push_back(r.probe);
    steps.push_back(r.step);
    pos.push_back(r.position);
  }
  h5::writeStrings(g.get(), "case", cases, "1");
  h5::writeInts(g.get(), "step", steps, "1");
  h5::writeStrings(g.get(), "probe", probes, "1");
  h5::writeDoubles(g.get(), "position", flat(pos), {n, 3}, "m");
  const char* k = "probe_velocities";
  auto scalar = [&](const char* name, auto get, const char* unit) {
    if (!column(rows, [&](const ProbeVelocity& r) { return get(r).has_value(); }, k, name)) return;
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(*get(r));
    h5::writeDoubles(g.get(), name, v, {n}, unit);
  };
  auto vector = [&](const char* name, auto get, const char* unit) {
    if (!column(rows, [&](const ProbeVelocity& r) { return get(r).has_value(); }, k, name)) return;
    std::vector<V3> v;
    for (const auto& r : rows) v.push_back(*get(r));
    h5::writeDoubles(g.get(), name, flat(v), {n, 3}, unit);
  };
  scalar("flume_metre", [](const ProbeVelocity& r) { return r.flumeMetre; }, "m");
  vector("mean_velocity", [](const ProbeVelocity& r) { return r.meanVelocity; }, "m/s");
  vector("velocity_fluctuation", [](const ProbeVelocity& r) { return r.velocityFluctuation; }, "m/s");
  scalar("mean_speed", [](const ProbeVelocity& r) { return r.meanSpeed; }, "m/s");
  scalar("speed_fluctuation", [](const ProbeVelocity& r) { return r.speedFluctuation; }, "m/s");
  scalar("uncertainty", [](const ProbeVelocity& r) { return r.uncertainty; }, "m/s");
}

void writeCounts(hid_t root, const std::vector<DisplacedCount>& rows) {
  if (rows.empty()) return;
  Id g = h5::createGroup(root, "displaced_counts");
  h5::writeAttr(g.get(), "kind", std::string("displaced-stone counts: one row per case, flow step and threshold"));
  std::vector<std::string> cases;
  std::vector<long long> steps, counts;
  std::vector<double> th;
  for (const auto& r : rows) {
    cases.push_back(r.caseName);
    steps.push_back(r.step);
    counts.push_back(r.count);
    th.push_back(r.threshold);
  }
  h5::writeStrings(g.get(), "case", cases, "1");
  h5::writeInts(g.get(), "step", steps, "1");
  h5::writeDoubles(g.get(), "threshold", th, {}, "Dn50");
  h5::writeInts(g.get(), "count", counts, "1");
  const char* k = "displaced_counts";
  if (column(rows, [](const DisplacedCount& r) { return r.dn50.has_value(); }, k, "dn50")) {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(*r.dn50);
    h5::writeDoubles(g.get(), "dn50", v, {}, "m");
  }
  if (column(rows, [](const DisplacedCount& r) { return r.uncertainty.has_value(); }, k, "uncertainty")) {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(*r.uncertainty);
    h5::writeDoubles(g.get(), "uncertainty", v, {}, "1");
  }
}

Id openOrCreate(hid_t parent, const std::string& name) {
  return h5::exists(parent, name) ? h5::openGroup(parent, name) : h5::createGroup(parent, name);
}

void writeGrids(hid_t root, const std::vector<HeightDifferenceGrid>& grids) {
  if (grids.empty()) return;
  Id g = h5::createGroup(root, "height_differences");
  h5::writeAttr(g.get(), "kind", std::string("height-difference grids: /height_differences/<case>/<step>"));
  for (const auto& r : grids) {
    Id c = openOrCreate(g.get(), r.caseName);
    Id s = h5::createGroup(c.get(), std::to_string(r.step));
    h5::writeAttr(s.get(), "x0", r.x0);
    h5::writeAttr(s.get(), "y0", r.y0);
    h5::writeAttr(s.get(), "spacing", r.spacing);
    h5::writeAttr(s.get(), "coordinate_unit", std::string("m"));
    h5::writeDoubles(s.get(), "height_difference", r.values, {r.ny, r.nx}, "m");
    Id ds(H5Dopen2(s.get(), "height_difference", H5P_DEFAULT));
    h5::writeAttr(ds.get(), "layout", std::string("[ny, nx]; row j is y0 + j spacing, column i is x0 + i spacing; NaN: no data"));
    h5::writeAttr(ds.get(), "meaning", std::string("scan after the flow step minus the scan before; erosion < 0, deposition > 0"));
    if (r.uncertainty) h5::writeAttr(ds.get(), "uncertainty", *r.uncertainty);
  }
}

void writeSeries(hid_t root, const std::vector<ParticleSeries>& series) {
  if (series.empty()) return;
  Id g = h5::createGroup(root, "particle_series");
  h5::writeAttr(g.get(), "kind", std::string("particle time series: /particle_series/<case>/<particle>"));
  for (const auto& r : series) {
    Id c = openOrCreate(g.get(), r.caseName);
    Id s = h5::createGroup(c.get(), r.particle);
    const hsize_t n = r.time.size();
    h5::writeDoubles(s.get(), "time", r.time, {}, "s");
    h5::writeDoubles(s.get(), "position", flat(r.position), {n, 3}, "m");
    if (r.positionUncertainty) {
      Id ds(H5Dopen2(s.get(), "position", H5P_DEFAULT));
      h5::writeAttr(ds.get(), "uncertainty", *r.positionUncertainty);
    }
    if (!r.velocity.empty()) {
      h5::writeDoubles(s.get(), "velocity", flat(r.velocity), {n, 3}, "m/s");
      if (r.velocityUncertainty) {
        Id ds(H5Dopen2(s.get(), "velocity", H5P_DEFAULT));
        h5::writeAttr(ds.get(), "uncertainty", *r.velocityUncertainty);
      }
    }
  }
}

// ---------------------------------------------------------------------------------- reading
std::string dimsText(const std::vector<hsize_t>& d) {
  std::ostringstream o;
  o << "[";
  for (std::size_t i = 0; i < d.size(); ++i) o << (i ? ", " : "") << d[i];
  o << "]";
  return o.str();
}

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}
  MeasuredData read();

 private:
  [[noreturn]] void refuse(const std::string& place, const std::string& what) const {
    throw configError(path_ + ": " + place + ": " + what);
  }
  // Checks presence, unit and shape; returns the first dimension (rows).
  void checkDataset(hid_t g, const std::string& group, const std::string& name,
                    const std::string& unit, std::size_t rows, std::size_t cols, bool text) const;
  void readProbes(hid_t g);
  void readCounts(hid_t g);
  void readGrids(hid_t g);
  void readSeries(hid_t g);
  std::size_t rowsOf(hid_t g, const std::string& group, const std::string& name) const;

  std::string path_;
  MeasuredData d_;
  std::vector<std::string> gridPath_, seriesPath_;
};

void Reader::checkDataset(hid_t g, const std::string& group, const std::string& name,
                          const std::string& unit, std::size_t rows, std::size_t cols,
                          bool text) const {
  const std::string place = group + "/" + name;
  if (!h5::exists(g, name)) refuse(place, "missing column (required dataset not found)");
  const auto info = h5::describe(g, name);
  if (text) {
    if (!info.isString) refuse(place, "expected text");
  } else {
    if (info.isString) refuse(place, "expected numbers, found text");
    if (!info.hasUnit) refuse(place, "no 'unit' attribute (expected unit '" + unit + "')");
    if (info.unit != unit)
      refuse(place, "wrong unit '" + info.unit + "' (expected '" + unit + "')");
  }
  std::vector<hsize_t> want{rows};
  if (cols > 0) want.push_back(cols);
  if (info.dims != want)
    refuse(place, "shape mismatch: " + dimsText(info.dims) + " (expected " + dimsText(want) + ")");
}

std::size_t Reader::rowsOf(hid_t g, const std::string& group, const std::string& name) const {
  if (!h5::exists(g, name)) refuse(group + "/" + name, "missing column (required dataset not found)");
  const auto info = h5::describe(g, name);
  if (info.dims.empty()) refuse(group + "/" + name, "shape mismatch: a scalar (expected one value per record)");
  return info.dims[0];
}

V3 at3(const std::vector<double>& v, std::size_t i) { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }

void Reader::readProbes(hid_t root) {
  const std::string grp = "/probe_velocities";
  Id g = h5::openGroup(root, "probe_velocities");
  const std::size_t n = rowsOf(g.get(), grp, "case");
  checkDataset(g.get(), grp, "case", "", n, 0, true);
  checkDataset(g.get(), grp, "step", "1", n, 0, false);
  checkDataset(g.get(), grp, "probe", "", n, 0, true);
  checkDataset(g.get(), grp, "position", "m", n, 3, false);
  auto opt = [&](const char* name, const char* unit, std::size_t cols) {
    if (!h5::exists(g.get(), name)) return std::vector<double>{};
    checkDataset(g.get(), grp, name, unit, n, cols, false);
    return h5::readDoubles(g.get(), name);
  };
  const auto cases = h5::readStrings(g.get(), "case");
  const auto probes = h5::readStrings(g.get(), "probe");
  const auto steps = h5::readDoubles(g.get(), "step");
  const auto pos = h5::readDoubles(g.get(), "position");
  const auto fm = opt("flume_metre", "m", 0);
  const auto mv = opt("mean_velocity", "m/s", 3);
  const auto vf = opt("velocity_fluctuation", "m/s", 3);
  const auto ms = opt("mean_speed", "m/s", 0);
  const auto sf = opt("speed_fluctuation", "m/s", 0);
  const auto un = opt("uncertainty", "m/s", 0);
  for (std::size_t i = 0; i < n; ++i) {
    ProbeVelocity r;
    r.caseName = cases[i];
    if (steps[i] != std::floor(steps[i]) || std::fabs(steps[i]) > 1e9)
      refuse(grp + "/step[" + std::to_string(i) + "]", "not an integer flow step");
    r.step = static_cast<int>(steps[i]);
    r.probe = probes[i];
    r.position = at3(pos, i);
    if (!fm.empty()) r.flumeMetre = fm[i];
    if (!mv.empty()) r.meanVelocity = at3(mv, i);
    if (!vf.empty()) r.velocityFluctuation = at3(vf, i);
    if (!ms.empty()) r.meanSpeed = ms[i];
    if (!sf.empty()) r.speedFluctuation = sf[i];
    if (!un.empty()) r.uncertainty = un[i];
    d_.probes.push_back(std::move(r));
  }
}

void Reader::readCounts(hid_t root) {
  const std::string grp = "/displaced_counts";
  Id g = h5::openGroup(root, "displaced_counts");
  const std::size_t n = rowsOf(g.get(), grp, "case");
  checkDataset(g.get(), grp, "case", "", n, 0, true);
  checkDataset(g.get(), grp, "step", "1", n, 0, false);
  checkDataset(g.get(), grp, "threshold", "Dn50", n, 0, false);
  checkDataset(g.get(), grp, "count", "1", n, 0, false);
  auto opt = [&](const char* name, const char* unit) {
    if (!h5::exists(g.get(), name)) return std::vector<double>{};
    checkDataset(g.get(), grp, name, unit, n, 0, false);
    return h5::readDoubles(g.get(), name);
  };
  const auto cases = h5::readStrings(g.get(), "case");
  const auto steps = h5::readDoubles(g.get(), "step");
  const auto th = h5::readDoubles(g.get(), "threshold");
  const auto cnt = h5::readDoubles(g.get(), "count");
  const auto dn = opt("dn50", "m");
  const auto un = opt("uncertainty", "1");
  for (std::size_t i = 0; i < n; ++i) {
    DisplacedCount r;
    r.caseName = cases[i];
    if (steps[i] != std::floor(steps[i]) || std::fabs(steps[i]) > 1e9)
      refuse(grp + "/step[" + std::to_string(i) + "]", "not an integer flow step");
    r.step = static_cast<int>(steps[i]);
    r.threshold = th[i];
    if (std::isnan(cnt[i]) || cnt[i] != std::floor(cnt[i]))
      refuse(grp + "/count[" + std::to_string(i) + "]", "not an integer count");
    r.count = static_cast<long long>(cnt[i]);
    if (!dn.empty()) r.dn50 = dn[i];
    if (!un.empty()) r.uncertainty = un[i];
    d_.counts.push_back(std::move(r));
  }
}

void Reader::readGrids(hid_t root) {
  Id g = h5::openGroup(root, "height_differences");
  for (const auto& c : h5::children(g.get())) {
    if (!h5::isGroup(g.get(), c)) continue;
    Id cg = h5::openGroup(g.get(), c);
    for (const auto& s : h5::children(cg.get())) {
      const std::string grp = "/height_differences/" + c + "/" + s;
      if (!h5::isGroup(cg.get(), s)) continue;
      Id sg = h5::openGroup(cg.get(), s);
      HeightDifferenceGrid r;
      r.caseName = c;
      try {
        std::size_t used = 0;
        r.step = std::stoi(s, &used);
        if (used != s.size()) throw std::invalid_argument(s);
      } catch (const std::exception&) {
        refuse(grp, "group name '" + s + "' is not a flow step number");
      }
      for (const char* a : {"x0", "y0", "spacing"}) {
        const auto v = h5::readNumberAttr(sg.get(), a);
        if (!v) refuse(grp, std::string("missing attribute '") + a + "' (m)");
        (a[0] == 'x' ? r.x0 : a[0] == 'y' ? r.y0 : r.spacing) = *v;
      }
      const auto cu = h5::readStringAttr(sg.get(), "coordinate_unit");
      if (!cu) refuse(grp, "missing attribute 'coordinate_unit' (expected 'm')");
      if (*cu != "m") refuse(grp, "coordinate_unit: wrong unit '" + *cu + "' (expected 'm')");
      if (!h5::exists(sg.get(), "height_difference"))
        refuse(grp + "/height_difference", "missing column (required dataset not found)");
      const auto info = h5::describe(sg.get(), "height_difference");
      if (info.dims.size() != 2)
        refuse(grp + "/height_difference", "shape mismatch: " + dimsText(info.dims) + " (expected [ny, nx])");
      checkDataset(sg.get(), grp, "height_difference", "m", info.dims[0], info.dims[1], false);
      r.ny = info.dims[0];
      r.nx = info.dims[1];
      r.values = h5::readDoubles(sg.get(), "height_difference");
      Id ds(H5Dopen2(sg.get(), "height_difference", H5P_DEFAULT));
      r.uncertainty = h5::readNumberAttr(ds.get(), "uncertainty");
      gridPath_.push_back(grp);
      d_.heightDifferences.push_back(std::move(r));
    }
  }
}

void Reader::readSeries(hid_t root) {
  Id g = h5::openGroup(root, "particle_series");
  for (const auto& c : h5::children(g.get())) {
    if (!h5::isGroup(g.get(), c)) continue;
    Id cg = h5::openGroup(g.get(), c);
    for (const auto& p : h5::children(cg.get())) {
      if (!h5::isGroup(cg.get(), p)) continue;
      const std::string grp = "/particle_series/" + c + "/" + p;
      Id pg = h5::openGroup(cg.get(), p);
      ParticleSeries r;
      r.caseName = c;
      r.particle = p;
      const std::size_t n = rowsOf(pg.get(), grp, "time");
      checkDataset(pg.get(), grp, "time", "s", n, 0, false);
      checkDataset(pg.get(), grp, "position", "m", n, 3, false);
      r.time = h5::readDoubles(pg.get(), "time");
      const auto pos = h5::readDoubles(pg.get(), "position");
      for (std::size_t i = 0; i < n; ++i) r.position.push_back(at3(pos, i));
      {
        Id ds(H5Dopen2(pg.get(), "position", H5P_DEFAULT));
        r.positionUncertainty = h5::readNumberAttr(ds.get(), "uncertainty");
      }
      if (h5::exists(pg.get(), "velocity")) {
        checkDataset(pg.get(), grp, "velocity", "m/s", n, 3, false);
        const auto vel = h5::readDoubles(pg.get(), "velocity");
        for (std::size_t i = 0; i < n; ++i) r.velocity.push_back(at3(vel, i));
        Id ds(H5Dopen2(pg.get(), "velocity", H5P_DEFAULT));
        r.velocityUncertainty = h5::readNumberAttr(ds.get(), "uncertainty");
      }
      seriesPath_.push_back(grp);
      d_.particles.push_back(std::move(r));
    }
  }
}

MeasuredData Reader::read() {
  if (!fs::exists(path_)) throw ioError(path_ + ": file not found (expected a measured-data file, HDF5)");
  Id f;
  try {
    f = h5::openFileReadOnly(path_);
  } catch (const Error&) {
    throw ioError(path_ + ": cannot be opened as HDF5 (expected a measured-data file)");
  }
  const auto format = h5::readStringAttr(f.get(), "format");
  if (!format)
    refuse("/", std::string("no 'format' attribute (expected format = '") + kMeasuredFormat + "')");
  if (*format != kMeasuredFormat)
    refuse("/", "format = '" + *format + "' (expected '" + kMeasuredFormat + "')");
  const auto version = h5::readNumberAttr(f.get(), "version");
  if (!version) refuse("/", "no 'version' attribute (expected version = 1)");
  if (*version != static_cast<double>(kMeasuredVersion)) {
    std::ostringstream v;
    v << *version;
    refuse("/", "unknown version " + v.str() + " (this build reads version " +
                    std::to_string(kMeasuredVersion) + ")");
  }
  d_.source = h5::readStringAttr(f.get(), "source").value_or("");
  // Further root attributes that are text are kept as notes.
  for (const auto& n : h5::attributeNames(f.get())) {
    if (n == "format" || n == "version" || n == "source") continue;
    if (auto s = h5::readStringAttr(f.get(), n)) d_.notes[n] = *s;
  }
  try {
    if (h5::isGroup(f.get(), "probe_velocities")) readProbes(f.get());
    if (h5::isGroup(f.get(), "displaced_counts")) readCounts(f.get());
    if (h5::isGroup(f.get(), "height_differences")) readGrids(f.get());
    if (h5::isGroup(f.get(), "particle_series")) readSeries(f.get());
  } catch (const Error& e) {
    const std::string m = e.what();
    if (m.rfind(path_, 0) == 0) throw;
    throw Error(e.code(), path_ + ": " + m);
  }
  const std::string path = path_;
  const auto& gridPath = gridPath_;
  const auto& seriesPath = seriesPath_;
  validate(d_, [&](RecordKind k, std::size_t row, const std::string& field) {
    std::string base;
    switch (k) {
      case RecordKind::ProbeVelocity:
        base = "/probe_velocities/" + (field.empty() ? std::string("[") + std::to_string(row) + "]"
                                                     : field + "[" + std::to_string(row) + "]");
        break;
      case RecordKind::DisplacedCount:
        base = "/displaced_counts/" + (field.empty() ? std::string("[") + std::to_string(row) + "]"
                                                     : field + "[" + std::to_string(row) + "]");
        break;
      case RecordKind::HeightDifference: base = gridPath[row] + (field.empty() ? "" : "/" + field); break;
      case RecordKind::ParticleSeries: base = seriesPath[row] + (field.empty() ? "" : "/" + field); break;
    }
    return path + ": " + base;
  });
  return d_;
}

}  // namespace

void writeMeasured(const MeasuredData& d, const std::string& path) {
  validate(d, memoryLocator(d, path));
  const std::string tmp = path + ".tmp";
  {
    Id f;
    try {
      f = h5::createFile(tmp);
    } catch (const Error&) {
      throw ioError("cannot create " + tmp + " (is the folder there and writable?)");
    }
    try {
      h5::writeAttr(f.get(), "format", std::string(kMeasuredFormat));
      h5::writeAttr(f.get(), "version", kMeasuredVersion);
      h5::writeAttr(f.get(), "source", d.source);
      for (const auto& [k, v] : d.notes)
        if (k != "format" && k != "version" && k != "source") h5::writeAttr(f.get(), k, v);
      writeProbes(f.get(), d.probes);
      writeCounts(f.get(), d.counts);
      writeGrids(f.get(), d.heightDifferences);
      writeSeries(f.get(), d.particles);
    } catch (const Error& e) {
      f.reset();
      std::error_code ec;
      fs::remove(tmp, ec);
      if (e.code() == ExitCode::Config) throw Error(e.code(), path + ": " + e.what());
      throw ioError(path + ": " + e.what());
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw ioError("cannot rename " + tmp + " to " + path + ": " + ec.message());
}

MeasuredData readMeasured(const std::string& path) { return Reader(path).read(); }

}  // namespace armorflow::analysis
