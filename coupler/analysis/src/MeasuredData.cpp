#include "armorflow/analysis/MeasuredData.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <tuple>

#include "armorflow/common/Error.hpp"

namespace armorflow::analysis {
namespace {

std::string num(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

[[noreturn]] void refuse(const std::string& where, const std::string& what) {
  throw configError(where + ": " + what);
}

void checkName(const std::string& name, const std::string& what, const std::string& where) {
  if (name.empty()) refuse(where, what + " is empty (expected a name)");
  if (name.find('/') != std::string::npos || name == "." || name == "..")
    refuse(where, what + " '" + name + "' cannot be used as a group name (no '/', not '.' or '..')");
}

void checkStep(int step, const std::string& where) {
  if (step < 1) refuse(where, "flow step " + std::to_string(step) + " (expected an integer >= 1)");
}

void checkFinite(double v, const std::string& unit, const std::string& where) {
  if (std::isnan(v)) refuse(where, "value NaN: not a number (missing values are left out, not NaN)");
  if (!std::isfinite(v)) refuse(where, "value " + num(v) + " " + unit + ": not finite");
}

void checkNonNegative(double v, const std::string& unit, const std::string& what,
                      const std::string& where) {
  checkFinite(v, unit, where);
  if (v < 0) refuse(where, "value " + num(v) + " " + unit + ": negative " + what + " (expected >= 0)");
}

void checkUncertainty(const std::optional<double>& u, const std::string& unit,
                      const std::string& where) {
  if (!u) return;
  checkFinite(*u, unit, where);
  if (*u < 0) refuse(where, "value " + num(*u) + " " + unit + ": negative uncertainty (expected > 0)");
  if (*u == 0)
    refuse(where, "value 0 " + unit +
                      ": zero uncertainty (expected > 0; leave the uncertainty out if unknown)");
}

}  // namespace

const char* kindName(RecordKind k) {
  switch (k) {
    case RecordKind::ProbeVelocity: return "probe_velocities";
    case RecordKind::HeightDifference: return "height_differences";
    case RecordKind::DisplacedCount: return "displaced_counts";
    case RecordKind::ParticleSeries: return "particle_series";
  }
  return "?";
}

std::vector<std::string> MeasuredData::cases() const {
  std::set<std::string> s;
  for (const auto& r : probes) s.insert(r.caseName);
  for (const auto& r : heightDifferences) s.insert(r.caseName);
  for (const auto& r : counts) s.insert(r.caseName);
  for (const auto& r : particles) s.insert(r.caseName);
  return {s.begin(), s.end()};
}

MeasuredData MeasuredData::only(const std::string& c) const {
  MeasuredData d;
  d.source = source;
  d.notes = notes;
  auto pick = [&](const auto& from, auto& to) {
    for (const auto& r : from)
      if (r.caseName == c) to.push_back(r);
  };
  pick(probes, d.probes);
  pick(heightDifferences, d.heightDifferences);
  pick(counts, d.counts);
  pick(particles, d.particles);
  return d;
}

void MeasuredData::append(const MeasuredData& o) {
  if (source.empty()) source = o.source;
  for (const auto& [k, v] : o.notes) notes.emplace(k, v);
  probes.insert(probes.end(), o.probes.begin(), o.probes.end());
  heightDifferences.insert(heightDifferences.end(), o.heightDifferences.begin(),
                           o.heightDifferences.end());
  counts.insert(counts.end(), o.counts.begin(), o.counts.end());
  particles.insert(particles.end(), o.particles.begin(), o.particles.end());
}

std::string describeRecord(const MeasuredData& d, RecordKind kind, std::size_t row) {
  std::ostringstream o;
  o << kindName(kind) << " record " << row + 1;
  switch (kind) {
    case RecordKind::ProbeVelocity: {
      const auto& r = d.probes.at(row);
      o << " (case '" << r.caseName << "', step " << r.step << ", probe '" << r.probe << "')";
      break;
    }
    case RecordKind::HeightDifference: {
      const auto& r = d.heightDifferences.at(row);
      o << " (case '" << r.caseName << "', step " << r.step << ")";
      break;
    }
    case RecordKind::DisplacedCount: {
      const auto& r = d.counts.at(row);
      o << " (case '" << r.caseName << "', step " << r.step << ", threshold " << r.threshold
        << " Dn50)";
      break;
    }
    case RecordKind::ParticleSeries: {
      const auto& r = d.particles.at(row);
      o << " (case '" << r.caseName << "', particle '" << r.particle << "')";
      break;
    }
  }
  return o.str();
}

Locator memoryLocator(const MeasuredData& d, const std::string& origin) {
  return [&d, origin](RecordKind k, std::size_t row, const std::string& field) {
    return origin + ": " + describeRecord(d, k, row) + (field.empty() ? "" : ", " + field);
  };
}

void validate(const MeasuredData& d, const Locator& where) {
  using K = RecordKind;
  // Probe velocities.
  std::map<std::tuple<std::string, int, std::string>, std::size_t> seenProbe;
  for (std::size_t i = 0; i < d.probes.size(); ++i) {
    const auto& r = d.probes[i];
    checkName(r.caseName, "case name", where(K::ProbeVelocity, i, "case"));
    checkStep(r.step, where(K::ProbeVelocity, i, "step"));
    if (r.probe.empty()) refuse(where(K::ProbeVelocity, i, "probe"), "probe name is empty");
    if (r.flumeMetre) checkFinite(*r.flumeMetre, "m", where(K::ProbeVelocity, i, "flume_metre"));
    for (double v : r.position) checkFinite(v, "m", where(K::ProbeVelocity, i, "position"));
    if (!r.meanVelocity && !r.meanSpeed)
      refuse(where(K::ProbeVelocity, i, ""),
             "neither mean velocity components nor mean speed given (expected at least one)");
    if (r.meanVelocity)
      for (double v : *r.meanVelocity) checkFinite(v, "m/s", where(K::ProbeVelocity, i, "mean_velocity"));
    if (r.velocityFluctuation)
      for (double v : *r.velocityFluctuation)
        checkNonNegative(v, "m/s", "fluctuation", where(K::ProbeVelocity, i, "velocity_fluctuation"));
    if (r.meanSpeed) checkNonNegative(*r.meanSpeed, "m/s", "speed", where(K::ProbeVelocity, i, "mean_speed"));
    if (r.speedFluctuation)
      checkNonNegative(*r.speedFluctuation, "m/s", "fluctuation",
                       where(K::ProbeVelocity, i, "speed_fluctuation"));
    checkUncertainty(r.uncertainty, "m/s", where(K::ProbeVelocity, i, "uncertainty"));
    auto [it, fresh] = seenProbe.emplace(std::make_tuple(r.caseName, r.step, r.probe), i);
    if (!fresh)
      refuse(where(K::ProbeVelocity, i, ""),
             "duplicate record: the same case, step and probe as " +
                 where(K::ProbeVelocity, it->second, ""));
  }
  // Height differences.
  std::map<std::pair<std::string, int>, std::size_t> seenGrid;
  for (std::size_t i = 0; i < d.heightDifferences.size(); ++i) {
    const auto& r = d.heightDifferences[i];
    checkName(r.caseName, "case name", where(K::HeightDifference, i, "case"));
    checkStep(r.step, where(K::HeightDifference, i, "step"));
    checkFinite(r.x0, "m", where(K::HeightDifference, i, "x0"));
    checkFinite(r.y0, "m", where(K::HeightDifference, i, "y0"));
    checkFinite(r.spacing, "m", where(K::HeightDifference, i, "spacing"));
    if (r.spacing <= 0)
      refuse(where(K::HeightDifference, i, "spacing"),
             "value " + num(r.spacing) + " m: grid spacing must be > 0");
    if (r.nx == 0 || r.ny == 0 || r.values.size() != r.nx * r.ny)
      refuse(where(K::HeightDifference, i, "height_difference"),
             "shape mismatch: " + std::to_string(r.values.size()) + " values for a grid of " +
                 std::to_string(r.ny) + " x " + std::to_string(r.nx) + " points (ny x nx)");
    for (std::size_t k = 0; k < r.values.size(); ++k)
      if (std::isinf(r.values[k]))
        refuse(where(K::HeightDifference, i, "height_difference[" + std::to_string(k / r.nx) + "][" +
                                                 std::to_string(k % r.nx) + "]"),
               "value " + num(r.values[k]) + " m: not finite (NaN marks a point without data)");
    checkUncertainty(r.uncertainty, "m", where(K::HeightDifference, i, "uncertainty"));
    auto [it, fresh] = seenGrid.emplace(std::make_pair(r.caseName, r.step), i);
    if (!fresh)
      refuse(where(K::HeightDifference, i, ""),
             "duplicate record: the same case and step as " + where(K::HeightDifference, it->second, ""));
  }
  // Displaced counts.
  std::map<std::tuple<std::string, int, double>, std::size_t> seenCount;
  for (std::size_t i = 0; i < d.counts.size(); ++i) {
    const auto& r = d.counts[i];
    checkName(r.caseName, "case name", where(K::DisplacedCount, i, "case"));
    checkStep(r.step, where(K::DisplacedCount, i, "step"));
    checkFinite(r.threshold, "Dn50", where(K::DisplacedCount, i, "threshold"));
    if (r.threshold <= 0)
      refuse(where(K::DisplacedCount, i, "threshold"),
             "value " + num(r.threshold) + " Dn50: threshold must be > 0");
    if (r.count < 0)
      refuse(where(K::DisplacedCount, i, "count"),
             "value " + std::to_string(r.count) + ": negative count (expected >= 0)");
    if (r.dn50) {
      checkFinite(*r.dn50, "m", where(K::DisplacedCount, i, "dn50"));
      if (*r.dn50 <= 0) refuse(where(K::DisplacedCount, i, "dn50"), "value " + num(*r.dn50) + " m: Dn50 must be > 0");
    }
    checkUncertainty(r.uncertainty, "1", where(K::DisplacedCount, i, "uncertainty"));
    auto [it, fresh] = seenCount.emplace(std::make_tuple(r.caseName, r.step, r.threshold), i);
    if (!fresh)
      refuse(where(K::DisplacedCount, i, ""),
             "duplicate record: the same case, step and threshold as " +
                 where(K::DisplacedCount, it->second, ""));
  }
  // Particle series.
  std::map<std::pair<std::string, std::string>, std::size_t> seenSeries;
  for (std::size_t i = 0; i < d.particles.size(); ++i) {
    const auto& r = d.particles[i];
    checkName(r.caseName, "case name", where(K::ParticleSeries, i, "case"));
    checkName(r.particle, "particle name", where(K::ParticleSeries, i, "particle"));
    if (r.time.empty()) refuse(where(K::ParticleSeries, i, "time"), "no samples (expected at least one)");
    if (r.position.size() != r.time.size())
      refuse(where(K::ParticleSeries, i, "position"),
             "shape mismatch: " + std::to_string(r.position.size()) + " positions for " +
                 std::to_string(r.time.size()) + " times");
    if (!r.velocity.empty() && r.velocity.size() != r.time.size())
      refuse(where(K::ParticleSeries, i, "velocity"),
             "shape mismatch: " + std::to_string(r.velocity.size()) + " velocities for " +
                 std::to_string(r.time.size()) + " times");
    for (std::size_t k = 0; k < r.time.size(); ++k) {
      const std::string at = "[" + std::to_string(k) + "]";
      checkFinite(r.time[k], "s", where(K::ParticleSeries, i, "time" + at));
      if (k > 0 && !(r.time[k] > r.time[k - 1]))
        refuse(where(K::ParticleSeries, i, "time" + at),
               "value " + num(r.time[k]) + " s after " + num(r.time[k - 1]) +
                   " s: non-monotonic time (expected strictly increasing)");
      for (double v : r.position[k]) checkFinite(v, "m", where(K::ParticleSeries, i, "position" + at));
      if (!r.velocity.empty())
        for (double v : r.velocity[k]) checkFinite(v, "m/s", where(K::ParticleSeries, i, "velocity" + at));
    }
    checkUncertainty(r.positionUncertainty, "m", where(K::ParticleSeries, i, "position uncertainty"));
    checkUncertainty(r.velocityUncertainty, "m/s", where(K::ParticleSeries, i, "velocity uncertainty"));
    auto [it, fresh] = seenSeries.emplace(std::make_pair(r.caseName, r.particle), i);
    if (!fresh)
      refuse(where(K::ParticleSeries, i, ""),
             "duplicate record: the same case and particle as " + where(K::ParticleSeries, it->second, ""));
  }
}

}  // namespace armorflow::analysis
