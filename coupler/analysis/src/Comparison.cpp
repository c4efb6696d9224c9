#include "armorflow/analysis/Comparison.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <tuple>

namespace armorflow::analysis {
namespace {

constexpr Quantity kAll[] = {Quantity::MeanSpeed,        Quantity::MeanVelocity,
                             Quantity::SpeedFluctuation, Quantity::VelocityFluctuation,
                             Quantity::DisplacedCount,   Quantity::HeightDifference,
                             Quantity::ParticlePosition, Quantity::ParticleVelocity};

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

// Linear interpolation of a series at time t (t within [time.front(), time.back()]).
V3 interpolate(const std::vector<double>& time, const std::vector<V3>& v, double t) {
  const auto it = std::lower_bound(time.begin(), time.end(), t);
  const auto k = static_cast<std::size_t>(it - time.begin());
  if (k == 0) return v[0];
  if (k >= time.size()) return v.back();
  const double w = (t - time[k - 1]) / (time[k] - time[k - 1]);
  return {v[k - 1][0] + w * (v[k][0] - v[k - 1][0]), v[k - 1][1] + w * (v[k][1] - v[k - 1][1]),
          v[k - 1][2] + w * (v[k][2] - v[k - 1][2])};
}

}  // namespace

const char* quantityName(Quantity q) {
  switch (q) {
    case Quantity::MeanSpeed: return "mean_speed";
    case Quantity::MeanVelocity: return "mean_velocity";
    case Quantity::SpeedFluctuation: return "speed_fluctuation";
    case Quantity::VelocityFluctuation: return "velocity_fluctuation";
    case Quantity::DisplacedCount: return "displaced_count";
    case Quantity::HeightDifference: return "height_difference";
    case Quantity::ParticlePosition: return "particle_position";
    case Quantity::ParticleVelocity: return "particle_velocity";
  }
  return "?";
}

const char* quantityUnit(Quantity q) {
  switch (q) {
    case Quantity::DisplacedCount: return "stones";
    case Quantity::HeightDifference:
    case Quantity::ParticlePosition: return "m";
    default: return "m/s";
  }
}

std::optional<Quantity> quantityFromName(const std::string& name) {
  for (auto q : kAll)
    if (name == quantityName(q)) return q;
  return std::nullopt;
}

std::string quantityNames() {
  std::string s;
  for (auto q : kAll) s += (s.empty() ? "" : ", ") + std::string(quantityName(q));
  return s;
}

double advUncertainty(double value) {
  const double rel = 0.01 * std::fabs(value), abs = 0.025;
  return std::sqrt(rel * rel + abs * abs);
}

Metrics metricsOf(Quantity q, const std::vector<Residual>& rs) {
  Metrics m;
  m.quantity = q;
  m.n = rs.size();
  if (rs.empty()) return m;
  const double n = static_cast<double>(rs.size());
  double sum = 0, sum2 = 0, zsum = 0, z2 = 0;
  bool allSigma = true;
  for (const auto& r : rs) {
    sum += r.residual;
    sum2 += r.residual * r.residual;
    if (r.uncertainty && *r.uncertainty > 0) {
      const double z = r.residual / *r.uncertainty;
      zsum += z;
      z2 += z * z;
    } else {
      allSigma = false;
    }
  }
  m.bias = sum / n;
  m.rmse = std::sqrt(sum2 / n);
  if (allSigma) {
    m.biasSigma = zsum / n;
    m.rmseSigma = std::sqrt(z2 / n);
    m.chi2 = z2;
    m.reducedChi2 = z2 / n;
  }
  return m;
}

const Metrics* Comparison::find(Quantity q) const {
  for (const auto& m : metrics)
    if (m.quantity == q) return &m;
  return nullptr;
}

Comparison compare(const MeasuredData& meas, const MeasuredData& sim, const CompareOptions& opt) {
  Comparison c;
  auto add = [&](Quantity q, const std::string& rec, double mv, double sv, std::optional<double> u) -> Residual& {
    Residual r;
    r.quantity = q;
    r.record = rec;
    r.measured = mv;
    r.simulated = sv;
    r.residual = sv - mv;
    r.uncertainty = u;
    c.residuals.push_back(std::move(r));
    return c.residuals.back();
  };
  auto probeMeta = [](Residual& r, const ProbeVelocity& m) {
    r.step = m.step;
    r.location = m.probe;
    r.position = m.position;
    if (m.meanSpeed) {
      r.speed = *m.meanSpeed;
    } else if (m.meanVelocity) {
      const V3& v = *m.meanVelocity;
      r.speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }
  };
  // Probes.
  std::map<std::tuple<std::string, int, std::string>, const ProbeVelocity*> sp;
  for (const auto& r : sim.probes) sp[{r.caseName, r.step, r.probe}] = &r;
  for (const auto& m : meas.probes) {
    const std::string rec = "case " + m.caseName + " step " + std::to_string(m.step) + " probe " + m.probe;
    const auto it = sp.find({m.caseName, m.step, m.probe});
    if (it == sp.end()) {
      c.unmatched.push_back(rec);
      continue;
    }
    const ProbeVelocity& s = *it->second;
    auto sigma = [&](double value) -> std::optional<double> {
      if (m.uncertainty) return m.uncertainty;
      if (opt.defaultUncertainties) return advUncertainty(value);
      return std::nullopt;
    };
    if (m.meanSpeed && s.meanSpeed)
      probeMeta(add(Quantity::MeanSpeed, rec + " speed", *m.meanSpeed, *s.meanSpeed, sigma(*m.meanSpeed)), m);
    if (m.meanVelocity && s.meanVelocity)
      for (std::size_t a = 0; a < 3; ++a)
        probeMeta(add(Quantity::MeanVelocity, rec + " " + "uvw"[a], (*m.meanVelocity)[a], (*s.meanVelocity)[a],
                      sigma((*m.meanVelocity)[a])),
                  m);
    if (m.speedFluctuation && s.speedFluctuation)
      probeMeta(add(Quantity::SpeedFluctuation, rec + " speed_std", *m.speedFluctuation, *s.speedFluctuation,
                    std::nullopt),
                m);
    if (m.velocityFluctuation && s.velocityFluctuation)
      for (std::size_t a = 0; a < 3; ++a)
        probeMeta(add(Quantity::VelocityFluctuation, rec + " " + "uvw"[a] + "_std", (*m.velocityFluctuation)[a],
                      (*s.velocityFluctuation)[a], std::nullopt),
                  m);
  }
  // Counts.
  std::map<std::tuple<std::string, int, double>, const DisplacedCount*> sc;
  for (const auto& r : sim.counts) sc[{r.caseName, r.step, r.threshold}] = &r;
  for (const auto& m : meas.counts) {
    const std::string rec = "case " + m.caseName + " step " + std::to_string(m.step) + " > " +
                            fmt(m.threshold) + " Dn50";
    const auto it = sc.find({m.caseName, m.step, m.threshold});
    if (it == sc.end()) {
      c.unmatched.push_back(rec);
      continue;
    }
    std::optional<double> u = m.uncertainty;
    if (!u && opt.defaultUncertainties) u = std::max(1.0, std::sqrt(static_cast<double>(m.count)));
    add(Quantity::DisplacedCount, rec, static_cast<double>(m.count),
        static_cast<double>(it->second->count), u)
        .step = m.step;
  }
  // Grids: the measured lattice points that are also simulated points.
  std::map<std::pair<std::string, int>, const HeightDifferenceGrid*> sg;
  for (const auto& r : sim.heightDifferences) sg[{r.caseName, r.step}] = &r;
  for (const auto& m : meas.heightDifferences) {
    const std::string rec = "case " + m.caseName + " step " + std::to_string(m.step) + " height difference";
    const auto it = sg.find({m.caseName, m.step});
    if (it == sg.end()) {
      c.unmatched.push_back(rec);
      continue;
    }
    const auto& s = *it->second;
    const double tol = 1e-6 * m.spacing;
    const double oi = (m.x0 - s.x0) / s.spacing, oj = (m.y0 - s.y0) / s.spacing;
    if (std::fabs(s.spacing - m.spacing) > tol || std::fabs(oi - std::round(oi)) > 1e-6 ||
        std::fabs(oj - std::round(oj)) > 1e-6) {
      c.unmatched.push_back(rec + " (grids differ: spacing " + fmt(m.spacing) + " vs " + fmt(s.spacing) +
                            " m or origins not on a common lattice)");
      continue;
    }
    const long long di = std::llround(oi), dj = std::llround(oj);
    std::size_t used = 0;
    for (std::size_t j = 0; j < m.ny; ++j)
      for (std::size_t i = 0; i < m.nx; ++i) {
        const double mv = m.at(i, j);
        const long long si = static_cast<long long>(i) + di, sj = static_cast<long long>(j) + dj;
        if (std::isnan(mv) || si < 0 || sj < 0 || si >= static_cast<long long>(s.nx) ||
            sj >= static_cast<long long>(s.ny))
          continue;
        const double sv = s.at(static_cast<std::size_t>(si), static_cast<std::size_t>(sj));
        if (std::isnan(sv)) continue;
        ++used;
        const double x = m.x0 + m.spacing * static_cast<double>(i), y = m.y0 + m.spacing * static_cast<double>(j);
        Residual& r = add(Quantity::HeightDifference, rec + " at (" + fmt(x) + ", " + fmt(y) + ") m", mv, sv,
                          m.uncertainty);
        r.step = m.step;
        r.position = V3{x, y, std::nan("")};
      }
    if (used == 0) c.unmatched.push_back(rec + " (no common grid point with data)");
  }
  // Particle series.
  std::map<std::pair<std::string, std::string>, const ParticleSeries*> ss;
  for (const auto& r : sim.particles) ss[{r.caseName, r.particle}] = &r;
  for (const auto& m : meas.particles) {
    const std::string rec = "case " + m.caseName + " particle " + m.particle;
    const auto it = ss.find({m.caseName, m.particle});
    if (it == ss.end() || it->second->time.empty()) {
      c.unmatched.push_back(rec);
      continue;
    }
    const auto& s = *it->second;
    std::size_t used = 0;
    for (std::size_t k = 0; k < m.time.size(); ++k) {
      const double t = m.time[k];
      if (t < s.time.front() - 1e-12 || t > s.time.back() + 1e-12) continue;
      ++used;
      const std::string at = rec + " t = " + fmt(t) + " s ";
      const V3 p = interpolate(s.time, s.position, t);
      std::optional<double> speed;
      if (!m.velocity.empty()) {
        const V3& v = m.velocity[k];
        speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      }
      auto meta = [&](Residual& r) {
        r.location = m.particle;
        r.position = m.position[k];
        r.time = t;
        r.speed = speed;
      };
      for (std::size_t a = 0; a < 3; ++a)
        meta(add(Quantity::ParticlePosition, at + "xyz"[a], m.position[k][a], p[a], m.positionUncertainty));
      if (!m.velocity.empty() && !s.velocity.empty()) {
        const V3 v = interpolate(s.time, s.velocity, t);
        for (std::size_t a = 0; a < 3; ++a)
          meta(add(Quantity::ParticleVelocity, at + "uvw"[a], m.velocity[k][a], v[a], m.velocityUncertainty));
      }
    }
    if (used == 0) c.unmatched.push_back(rec + " (no measured time within the simulated span)");
  }
  for (auto q : kAll) {
    std::vector<Residual> rs;
    for (const auto& r : c.residuals)
      if (r.quantity == q) rs.push_back(r);
    if (!rs.empty()) c.metrics.push_back(metricsOf(q, rs));
  }
  return c;
}

std::string metricsTable(const Comparison& c) {
  std::ostringstream o;
  char line[256];
  std::snprintf(line, sizeof line, "%-22s %6s %12s %12s %8s %8s %12s %10s\n", "quantity", "n",
                "bias", "RMSE", "bias/sig", "RMSE/sig", "chi2", "chi2/n");
  o << line;
  for (const auto& m : c.metrics) {
    auto opt = [](const std::optional<double>& v) { return v ? fmt(*v) : std::string("-"); };
    const std::string unit = quantityUnit(m.quantity);
    std::snprintf(line, sizeof line, "%-22s %6zu %12s %12s %8s %8s %12s %10s\n",
                  quantityName(m.quantity), m.n, (fmt(m.bias) + " " + unit).c_str(),
                  (fmt(m.rmse) + " " + unit).c_str(), opt(m.biasSigma).c_str(),
                  opt(m.rmseSigma).c_str(), opt(m.chi2).c_str(), opt(m.reducedChi2).c_str());
    o << line;
  }
  if (!c.unmatched.empty()) {
    o << c.unmatched.size() << " measured record(s) without a simulated counterpart, e.g. "
      << c.unmatched.front() << "\n";
  }
  return o.str();
}

}  // namespace armorflow::analysis
