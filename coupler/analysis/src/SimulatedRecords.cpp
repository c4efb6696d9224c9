#include "armorflow/analysis/SimulatedRecords.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

#include "H5.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::analysis {
namespace {
namespace fs = std::filesystem;
using h5::Id;

constexpr int kTwoWay = 3, kSettle = 4;

struct Scan {
  std::string name;
  double time = 0;
  std::vector<double> ballPos, ballRadius;  // [balls*3], [balls]
  std::vector<double> position;             // [bodies*3]
  std::vector<double> ids, diameter;        // [bodies]
};

class RunReader {
 public:
  explicit RunReader(std::string path) : path_(std::move(path)) {}
  [[noreturn]] void refuse(const std::string& what) const { throw configError(path_ + ": " + what); }
  std::vector<double> need(hid_t g, const std::string& group, const std::string& name) const {
    if (!h5::exists(g, name)) refuse(group + "/" + name + " is missing");
    return h5::readDoubles(g, name);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// One grid for all scans (flume_report.scan_grid).
struct ScanGrid {
  double x0 = 0, y0 = 0, dx = 0;
  std::size_t nx = 0, ny = 0;
};

ScanGrid scanGrid(const std::vector<Scan>& scans, double dx) {
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  for (const auto& s : scans)
    for (std::size_t b = 0; b < s.ballRadius.size(); ++b)
      for (int a = 0; a < 2; ++a) {
        lo[a] = std::min(lo[a], s.ballPos[3 * b + static_cast<std::size_t>(a)] - s.ballRadius[b]);
        hi[a] = std::max(hi[a], s.ballPos[3 * b + static_cast<std::size_t>(a)] + s.ballRadius[b]);
      }
  if (!std::isfinite(lo[0])) throw configError("no balls in any scanned snapshot");
  ScanGrid g;
  g.dx = dx;
  const double i0 = std::floor(lo[0] / dx), j0 = std::floor(lo[1] / dx);
  const double i1 = std::ceil(hi[0] / dx), j1 = std::ceil(hi[1] / dx);
  g.x0 = i0 * dx;
  g.y0 = j0 * dx;
  g.nx = static_cast<std::size_t>(i1 - i0 + 1);
  g.ny = static_cast<std::size_t>(j1 - j0 + 1);
  return g;
}

// flume_report.height_map: highest ball surface over each point, NaN where no ball.
std::vector<double> heightMap(const Scan& s, const ScanGrid& g) {
  const double ninf = -std::numeric_limits<double>::infinity();
  std::vector<double> h(g.nx * g.ny, ninf);
  const auto nx = static_cast<long long>(g.nx), ny = static_cast<long long>(g.ny);
  for (std::size_t b = 0; b < s.ballRadius.size(); ++b) {
    const double cx = s.ballPos[3 * b], cy = s.ballPos[3 * b + 1], cz = s.ballPos[3 * b + 2];
    const double r = s.ballRadius[b];
    const long long iLo = std::max(static_cast<long long>(std::ceil((cx - r - g.x0) / g.dx)), 0LL);
    const long long iHi = std::min(static_cast<long long>(std::floor((cx + r - g.x0) / g.dx)), nx - 1);
    const long long jLo = std::max(static_cast<long long>(std::ceil((cy - r - g.y0) / g.dx)), 0LL);
    const long long jHi = std::min(static_cast<long long>(std::floor((cy + r - g.y0) / g.dx)), ny - 1);
    for (long long j = jLo; j <= jHi; ++j) {
      const double y = g.y0 + g.dx * static_cast<double>(j);
      for (long long i = iLo; i <= iHi; ++i) {
        const double x = g.x0 + g.dx * static_cast<double>(i);
        const double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
        if (!(d2 < r * r)) continue;
        double& cell = h[static_cast<std::size_t>(j) * g.nx + static_cast<std::size_t>(i)];
        cell = std::max(cell, cz + std::sqrt(r * r - d2));
      }
    }
  }
  for (auto& v : h)
    if (v == ninf) v = std::nan("");
  return h;
}

void probeStep(const std::vector<double>& seriesTime, const std::vector<double>& seriesStage,
               const std::vector<double>& probeTime, const std::vector<double>& probeVel,
               std::size_t nProbe, double tStart, double tEnd, std::vector<double>& meanSpeed,
               std::vector<double>& stdSpeed, std::vector<V3>& meanVel, std::vector<V3>& stdVel,
               std::size_t& samples) {
  double scale = 1.0;
  for (double t : seriesTime) scale = std::max(scale, std::fabs(t));
  std::vector<bool> sel(probeTime.size(), false);
  for (std::size_t s = 0; s < seriesTime.size(); ++s) {
    const double t = seriesTime[s];
    if (static_cast<int>(std::lround(seriesStage[s])) != kTwoWay || !(t > tStart) ||
        !(t <= tEnd + 1e-12 * scale))
      continue;
    std::size_t best = 0;
    double bestD = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < probeTime.size(); ++k) {
      const double dd = std::fabs(probeTime[k] - t);
      if (dd < bestD) {
        bestD = dd;
        best = k;
      }
    }
    if (!probeTime.empty() && bestD <= 1e-9 * scale) sel[best] = true;
  }
  samples = static_cast<std::size_t>(std::count(sel.begin(), sel.end(), true));
  meanSpeed.assign(nProbe, 0.0);
  stdSpeed.assign(nProbe, 0.0);
  meanVel.assign(nProbe, V3{0, 0, 0});
  stdVel.assign(nProbe, V3{0, 0, 0});
  if (samples == 0) return;
  const double n = static_cast<double>(samples);
  for (std::size_t p = 0; p < nProbe; ++p) {
    // Two passes (mean, then squared deviations), as numpy's mean and std.
    double sSum = 0;
    V3 cSum{0, 0, 0};
    for (std::size_t k = 0; k < sel.size(); ++k) {
      if (!sel[k]) continue;
      const double* u = &probeVel[(k * nProbe + p) * 3];
      sSum += std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
      for (int a = 0; a < 3; ++a) cSum[static_cast<std::size_t>(a)] += u[a];
    }
    const double sMean = sSum / n;
    V3 cMean{cSum[0] / n, cSum[1] / n, cSum[2] / n};
    double sVar = 0;
    V3 cVar{0, 0, 0};
    for (std::size_t k = 0; k < sel.size(); ++k) {
      if (!sel[k]) continue;
      const double* u = &probeVel[(k * nProbe + p) * 3];
      const double ds = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) - sMean;
      sVar += ds * ds;
      for (std::size_t a = 0; a < 3; ++a) cVar[a] += (u[a] - cMean[a]) * (u[a] - cMean[a]);
    }
    meanSpeed[p] = sMean;
    stdSpeed[p] = std::sqrt(sVar / n);
    meanVel[p] = cMean;
    stdVel[p] = {std::sqrt(cVar[0] / n), std::sqrt(cVar[1] / n), std::sqrt(cVar[2] / n)};
  }
}

std::vector<std::string> splitNames(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, ','))
    if (!cur.empty()) out.push_back(cur);
  return out;
}

std::string idName(double id) {
  std::ostringstream o;
  o << static_cast<unsigned long long>(id);
  return o.str();
}

}  // namespace

std::vector<std::size_t> flowStepEnds(const std::vector<SnapshotStage>& snaps) {
  std::vector<std::size_t> ends;
  bool seenTwoWay = false;
  for (std::size_t i = 0; i < snaps.size(); ++i) {
    if (snaps[i].stage == kTwoWay) seenTwoWay = true;
    const bool lastOfRun = i + 1 == snaps.size() || snaps[i + 1].stage != kSettle;
    if (snaps[i].stage == kSettle && lastOfRun && seenTwoWay) {
      ends.push_back(i);
      seenTwoWay = false;
    }
  }
  return ends;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

ScanRegion scanRegion(double x0, double y0, double x1, double y1, double dx) {
  // A bound within 1e-9 spacings of a lattice point is on it (0.4 / 0.01 is 40.000000000000007).
  const double eps = 1e-9;
  const double i0 = std::floor(x0 / dx + eps), j0 = std::floor(y0 / dx + eps);
  const double i1 = std::ceil(x1 / dx - eps), j1 = std::ceil(y1 / dx - eps);
  ScanRegion r;
  r.x0 = i0 * dx;
  r.y0 = j0 * dx;
  r.nx = static_cast<std::size_t>(i1 - i0 + 1);
  r.ny = static_cast<std::size_t>(j1 - j0 + 1);
  return r;
}

ExtractOptions optionsLike(const MeasuredData& m, const std::string& caseName) {
  ExtractOptions o;
  o.caseName = caseName;
  const auto d = m.only(caseName);
  o.probes = !d.probes.empty();
  o.thresholds.clear();
  for (const auto& c : d.counts)
    if (std::find(o.thresholds.begin(), o.thresholds.end(), c.threshold) == o.thresholds.end())
      o.thresholds.push_back(c.threshold);
  o.gridSpacing = d.heightDifferences.empty() ? 0.0 : d.heightDifferences.front().spacing;
  if (!d.heightDifferences.empty()) {
    const double dx = o.gridSpacing;
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
    for (const auto& g : d.heightDifferences) {
      if (g.spacing != dx) continue;  // another lattice cannot be matched (Comparison.cpp)
      x0 = std::min(x0, g.x0);
      y0 = std::min(y0, g.y0);
      x1 = std::max(x1, g.x0 + dx * static_cast<double>(g.nx - 1));
      y1 = std::max(y1, g.y0 + dx * static_cast<double>(g.ny - 1));
    }
    ScanRegion r;
    r.x0 = x0;
    r.y0 = y0;
    r.nx = static_cast<std::size_t>(std::lround((x1 - x0) / dx)) + 1;
    r.ny = static_cast<std::size_t>(std::lround((y1 - y0) / dx)) + 1;
    o.region = r;
  }
  for (const auto& p : d.particles) o.particles.push_back(p.particle);
  return o;
}

MeasuredData extractSimulated(const std::string& runDirOrFile, const ExtractOptions& opt) {
  const std::string path = fs::is_directory(runDirOrFile)
                               ? (fs::path(runDirOrFile) / "results.h5").string()
                               : runDirOrFile;
  RunReader rr(path);
  if (!fs::exists(path)) throw ioError(path + ": file not found (expected the run's results.h5)");
  Id f;
  try {
    f = h5::openFileReadOnly(path);
  } catch (const Error&) {
    throw ioError(path + ": cannot be opened as HDF5 (expected the run's results.h5)");
  }
  if (auto fmt = h5::readStringAttr(f.get(), "format"); fmt && *fmt != "armorflow-results")
    rr.refuse("format = '" + *fmt + "' (expected 'armorflow-results', a run's results.h5)");
  if (!h5::isGroup(f.get(), "snapshots")) rr.refuse("no /snapshots (the run wrote no output interval)");
  Id snapsG = h5::openGroup(f.get(), "snapshots");
  std::vector<SnapshotStage> snaps;
  for (const auto& name : h5::children(snapsG.get())) {
    Id g = h5::openGroup(snapsG.get(), name);
    const auto t = h5::readNumberAttr(g.get(), "time");
    const auto st = h5::readNumberAttr(g.get(), "stage");
    if (!t || !st) rr.refuse("/snapshots/" + name + " has no 'time' or 'stage' attribute");
    snaps.push_back({name, *t, static_cast<int>(std::lround(*st))});
  }
  if (snaps.empty()) rr.refuse("no /snapshots (the run wrote no output interval)");
  const auto ends = flowStepEnds(snaps);
  if (ends.empty()) {
    std::string stages;
    for (const auto& s : snaps) stages += std::to_string(s.stage);
    rr.refuse("no complete flow step (no settle-stage (4) snapshot after a two-way stage (3)); "
              "snapshot stages in order: " + stages);
  }
  MeasuredData out;
  out.source = "simulated: " + path;
  out.notes["definitions"] = "scripts/flume_report.py (docs/flume-outputs.md)";

  std::vector<std::size_t> wanted{0};
  wanted.insert(wanted.end(), ends.begin(), ends.end());
  const bool needScans = !opt.thresholds.empty() || opt.gridSpacing > 0;
  std::vector<Scan> scans;
  for (std::size_t i : wanted) {
    Scan s;
    s.name = snaps[i].name;
    s.time = snaps[i].time;
    if (needScans) {
      const std::string grp = "/snapshots/" + s.name + "/dem";
      if (!h5::isGroup(snapsG.get(), s.name + "/dem")) rr.refuse(grp + " is missing");
      Id d = h5::openGroup(snapsG.get(), s.name + "/dem");
      s.ballPos = rr.need(d.get(), grp, "ball_position");
      s.ballRadius = rr.need(d.get(), grp, "ball_radius");
      s.position = rr.need(d.get(), grp, "position");
      s.ids = rr.need(d.get(), grp, "id");
      s.diameter = rr.need(d.get(), grp, "diameter");
      if (s.ballPos.size() != 3 * s.ballRadius.size() || s.position.size() != 3 * s.ids.size() ||
          s.diameter.size() != s.ids.size())
        rr.refuse(grp + ": array lengths do not match (ball_position, ball_radius, position, id, diameter)");
    }
    scans.push_back(std::move(s));
  }

  // Probes.
  std::vector<double> seriesTime, seriesStage, probeTime, probeVel, probePos;
  std::vector<std::string> probeNames;
  std::size_t nProbe = 0;
  if (opt.probes && h5::isGroup(f.get(), "probes") && h5::isGroup(f.get(), "series")) {
    Id s = h5::openGroup(f.get(), "series");
    Id p = h5::openGroup(f.get(), "probes");
    if (h5::exists(s.get(), "time") && h5::exists(s.get(), "stage") && h5::exists(p.get(), "time") &&
        h5::exists(p.get(), "velocity")) {
      seriesTime = h5::readDoubles(s.get(), "time");
      seriesStage = h5::readDoubles(s.get(), "stage");
      probeTime = h5::readDoubles(p.get(), "time");
      const auto info = h5::describe(p.get(), "velocity");
      if (info.dims.size() != 3 || info.dims[2] != 3) rr.refuse("/probes/velocity is not [steps, probes, 3]");
      nProbe = info.dims[1];
      probeVel = h5::readDoubles(p.get(), "velocity");
      if (info.dims[0] != probeTime.size()) rr.refuse("/probes/velocity and /probes/time differ in length");
      probeNames = splitNames(h5::readStringAttr(p.get(), "names").value_or(""));
      if (probeNames.size() != nProbe) {
        probeNames.clear();
        for (std::size_t i = 0; i < nProbe; ++i) probeNames.push_back("probe" + std::to_string(i));
      }
      if (h5::exists(p.get(), "position")) probePos = h5::readDoubles(p.get(), "position");
      if (probePos.size() != 3 * nProbe) probePos.assign(3 * nProbe, 0.0);
    }
  }

  // Height maps (one grid for all scans) and the floor.
  ScanGrid grid;
  std::vector<std::vector<double>> maps;
  double floor = std::nan("");
  if (opt.gridSpacing > 0) {
    if (opt.region) {
      if (opt.region->nx == 0 || opt.region->ny == 0) rr.refuse("the scan region has no points");
      grid.x0 = opt.region->x0;
      grid.y0 = opt.region->y0;
      grid.dx = opt.gridSpacing;
      grid.nx = opt.region->nx;
      grid.ny = opt.region->ny;
    } else {
      try {
        grid = scanGrid(scans, opt.gridSpacing);
      } catch (const Error& e) {
        rr.refuse(e.what());
      }
    }
    if (static_cast<double>(grid.nx) * static_cast<double>(grid.ny) > 2e8)
      rr.refuse("a scan grid of spacing " + std::to_string(opt.gridSpacing) + " m would have more than 2e8 points");
    for (const auto& s : scans) maps.push_back(heightMap(s, grid));
    if (opt.floor) {
      floor = *opt.floor;
    } else if (!opt.floorNaN || opt.region) {
      floor = std::numeric_limits<double>::infinity();
      for (const auto& s : scans)
        for (std::size_t b = 0; b < s.ballRadius.size(); ++b)
          floor = std::min(floor, s.ballPos[3 * b + 2] - s.ballRadius[b]);
    }
  }

  for (std::size_t k = 1; k < scans.size(); ++k) {
    const Scan& prev = scans[k - 1];
    const Scan& cur = scans[k];
    const int step = static_cast<int>(k);
    if (nProbe > 0) {
      std::vector<double> ms, ss;
      std::vector<V3> mv, sv;
      std::size_t samples = 0;
      probeStep(seriesTime, seriesStage, probeTime, probeVel, nProbe, prev.time, cur.time, ms, ss,
                mv, sv, samples);
      if (samples > 0)
        for (std::size_t p = 0; p < nProbe; ++p) {
          ProbeVelocity r;
          r.caseName = opt.caseName;
          r.step = step;
          r.probe = probeNames[p];
          r.position = {probePos[3 * p], probePos[3 * p + 1], probePos[3 * p + 2]};
          r.meanVelocity = mv[p];
          r.velocityFluctuation = sv[p];
          r.meanSpeed = ms[p];
          r.speedFluctuation = ss[p];
          out.probes.push_back(std::move(r));
        }
    }
    if (!opt.thresholds.empty() && !cur.ids.empty()) {  // no stones: nothing to count
      // Stones matched by id (np.intersect1d): displacement of the body centre.
      std::map<unsigned long long, std::size_t> before;
      for (std::size_t i = 0; i < prev.ids.size(); ++i)
        before.emplace(static_cast<unsigned long long>(prev.ids[i]), i);
      std::vector<double> mag;
      std::map<unsigned long long, std::size_t> after;
      for (std::size_t i = 0; i < cur.ids.size(); ++i)
        after.emplace(static_cast<unsigned long long>(cur.ids[i]), i);
      for (const auto& [id, ib] : after) {
        const auto it = before.find(id);
        if (it == before.end()) continue;
        const std::size_t ia = it->second;
        const double dx = cur.position[3 * ib] - prev.position[3 * ia];
        const double dy = cur.position[3 * ib + 1] - prev.position[3 * ia + 1];
        const double dz = cur.position[3 * ib + 2] - prev.position[3 * ia + 2];
        mag.push_back(std::sqrt(dx * dx + dy * dy + dz * dz));
      }
      const double dn50 = median(cur.diameter);
      for (double th : opt.thresholds) {
        DisplacedCount c;
        c.caseName = opt.caseName;
        c.step = step;
        c.threshold = th;
        c.dn50 = dn50;
        c.count = static_cast<long long>(
            std::count_if(mag.begin(), mag.end(), [&](double m) { return m > th * dn50; }));
        out.counts.push_back(c);
      }
    }
    if (opt.gridSpacing > 0) {
      HeightDifferenceGrid g;
      g.caseName = opt.caseName;
      g.step = step;
      g.x0 = grid.x0;
      g.y0 = grid.y0;
      g.spacing = grid.dx;
      g.nx = grid.nx;
      g.ny = grid.ny;
      g.values.resize(grid.nx * grid.ny);
      for (std::size_t q = 0; q < g.values.size(); ++q) {
        double a = maps[k][q], b = maps[k - 1][q];
        if (!std::isnan(floor) && (opt.region || !std::isnan(a) || !std::isnan(b))) {
          if (std::isnan(a)) a = floor;  // the scan sees the floor where it has no stone
          if (std::isnan(b)) b = floor;
        }
        g.values[q] = a - b;
      }
      out.heightDifferences.push_back(std::move(g));
    }
  }

  // Particle series over every snapshot.
  if (opt.allParticles || !opt.particles.empty()) {
    std::map<std::string, std::size_t> index;
    for (const auto& name : opt.particles) {
      index.emplace(name, out.particles.size());
      ParticleSeries s;
      s.caseName = opt.caseName;
      s.particle = name;
      out.particles.push_back(std::move(s));
    }
    for (const auto& sn : snaps) {
      const std::string grp = "/snapshots/" + sn.name + "/dem";
      if (!h5::isGroup(snapsG.get(), sn.name + "/dem")) continue;
      Id d = h5::openGroup(snapsG.get(), sn.name + "/dem");
      const auto ids = rr.need(d.get(), grp, "id");
      const auto pos = rr.need(d.get(), grp, "position");
      const auto vel = rr.need(d.get(), grp, "velocity");
      if (pos.size() != 3 * ids.size() || vel.size() != 3 * ids.size())
        rr.refuse(grp + ": position/velocity do not match id in length");
      for (std::size_t i = 0; i < ids.size(); ++i) {
        const std::string name = idName(ids[i]);
        auto it = index.find(name);
        if (it == index.end()) {
          if (!opt.allParticles) continue;
          it = index.emplace(name, out.particles.size()).first;
          ParticleSeries s;
          s.caseName = opt.caseName;
          s.particle = name;
          out.particles.push_back(std::move(s));
        }
        auto& s = out.particles[it->second];
        if (!s.time.empty() && !(sn.time > s.time.back())) continue;  // repeated output time
        s.time.push_back(sn.time);
        s.position.push_back({pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]});
        s.velocity.push_back({vel[3 * i], vel[3 * i + 1], vel[3 * i + 2]});
      }
    }
    for (const auto& s : out.particles)
      if (s.time.empty()) rr.refuse("no stone with id '" + s.particle + "' in any snapshot");
  }
  return out;
}

}  // namespace armorflow::analysis
