#include "armorflow/analysis/Calibration.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include "JsonText.hpp"
#include "armorflow/analysis/MeasuredFile.hpp"
#include "armorflow/analysis/SimulatedRecords.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

namespace armorflow::analysis {
namespace fs = std::filesystem;
namespace {

const std::map<std::string, nlopt::algorithm>& algorithms() {
  static const std::map<std::string, nlopt::algorithm> a{{"bobyqa", nlopt::LN_BOBYQA},
                                                         {"neldermead", nlopt::LN_NELDERMEAD},
                                                         {"sbplx", nlopt::LN_SBPLX},
                                                         {"cobyla", nlopt::LN_COBYLA}};
  return a;
}

std::string stopText(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "misfit target reached";
    case nlopt::FTOL_REACHED: return "misfit change below ftol";
    case nlopt::XTOL_REACHED: return "step below xtol";
    case nlopt::MAXEVAL_REACHED: return "run budget (--max-runs) used up";
    case nlopt::MAXTIME_REACHED: return "time limit";
    default: return "stopped (" + std::to_string(static_cast<int>(r)) + ")";
  }
}

std::string fmt(double v, int prec = 6) {
  std::ostringstream o;
  o.precision(prec);
  o << v;
  return o.str();
}

}  // namespace

MeasuredData recordsFor(const MeasuredData& m, const std::vector<Quantity>& fit) {
  MeasuredData d;
  d.source = m.source;
  auto has = [&](Quantity q) { return std::find(fit.begin(), fit.end(), q) != fit.end(); };
  for (const auto& p : m.probes)
    if ((has(Quantity::MeanSpeed) && p.meanSpeed) || (has(Quantity::MeanVelocity) && p.meanVelocity))
      d.probes.push_back(p);
  if (has(Quantity::DisplacedCount)) d.counts = m.counts;
  if (has(Quantity::HeightDifference)) d.heightDifferences = m.heightDifferences;
  if (has(Quantity::ParticlePosition) || has(Quantity::ParticleVelocity)) d.particles = m.particles;
  return d;
}

void checkMeasuredForModel(const config::Document& base, const MeasuredData& measured,
                           const std::string& measuredPath, std::string& caseName,
                           std::vector<Quantity>& fit) {
  const auto cases = measured.cases();
  if (cases.empty()) throw configError(measuredPath + ": holds no records");
  if (caseName.empty()) {
    if (cases.size() > 1) {
      std::string list;
      for (const auto& c : cases) list += (list.empty() ? "" : ", ") + c;
      throw Error(ExitCode::Usage, measuredPath + " holds several cases (" + list + "): choose one with --case");
    }
    caseName = cases.front();
  } else if (std::find(cases.begin(), cases.end(), caseName) == cases.end()) {
    std::string list;
    for (const auto& c : cases) list += (list.empty() ? "" : ", ") + c;
    throw configError(measuredPath + ": no case '" + caseName + "' (cases: " + list + ")");
  }
  const MeasuredData d = measured.only(caseName);
  if (fit.empty()) {
    const bool speed = std::any_of(d.probes.begin(), d.probes.end(), [](const auto& p) { return p.meanSpeed.has_value(); });
    const bool comps = std::any_of(d.probes.begin(), d.probes.end(), [](const auto& p) { return p.meanVelocity.has_value(); });
    if (speed) fit.push_back(Quantity::MeanSpeed);
    else if (comps) fit.push_back(Quantity::MeanVelocity);
    if (!d.counts.empty()) fit.push_back(Quantity::DisplacedCount);
    if (fit.empty())
      throw configError(measuredPath + ": case '" + caseName +
                        "' has no probe velocities and no displaced counts: nothing to fit by default "
                        "(choose quantities with --fit)");
  }
  for (Quantity q : fit) {
    std::size_t n = 0;
    bool sigma = true;
    switch (q) {
      case Quantity::MeanSpeed:
        for (const auto& p : d.probes) n += p.meanSpeed ? 1 : 0;
        break;
      case Quantity::MeanVelocity:
        for (const auto& p : d.probes) n += p.meanVelocity ? 1 : 0;
        break;
      case Quantity::DisplacedCount: n = d.counts.size(); break;
      case Quantity::HeightDifference:
        n = d.heightDifferences.size();
        for (const auto& g : d.heightDifferences) sigma = sigma && g.uncertainty.has_value();
        break;
      case Quantity::ParticlePosition:
        n = d.particles.size();
        for (const auto& s : d.particles) sigma = sigma && s.positionUncertainty.has_value();
        break;
      case Quantity::ParticleVelocity:
        for (const auto& s : d.particles) n += s.velocity.empty() ? 0 : 1;
        for (const auto& s : d.particles) sigma = sigma && (s.velocity.empty() || s.velocityUncertainty.has_value());
        break;
      case Quantity::SpeedFluctuation:
      case Quantity::VelocityFluctuation: sigma = false; break;
    }
    if (!sigma)
      throw configError(measuredPath + ": " + quantityName(q) +
                        " has no stated uncertainty in case '" + caseName +
                        "', so it has no chi-square and cannot be fitted");
    if (n == 0)
      throw configError(measuredPath + ": case '" + caseName + "' has no " + quantityName(q) + " records to fit");
  }
  // Probes and steps of the measured data must exist in the model.
  const auto settings = coupling::readRunSettings(base);  // the config itself is valid
  const int steps = static_cast<int>(settings.steps.size());
  std::set<std::string> probeNames;
  if (const YAML::Node ps = base.at("cfd.probes"); ps && ps.IsSequence())
    for (const auto& p : ps)
      if (p["name"]) probeNames.insert(p["name"].as<std::string>());
  const MeasuredData used = recordsFor(d, fit);
  for (const auto& p : used.probes) {
    if (!probeNames.count(p.probe)) {
      std::string list;
      for (const auto& n : probeNames) list += (list.empty() ? "" : ", ") + n;
      throw configError(measuredPath + ": probe '" + p.probe + "' (case '" + caseName + "', step " +
                        std::to_string(p.step) + ") is not a probe of " + base.file() +
                        " (cfd.probes: " + (list.empty() ? "none" : list) + ")");
    }
    if (p.step > steps)
      throw configError(measuredPath + ": probe '" + p.probe + "' record of flow step " +
                        std::to_string(p.step) + ", but " + base.file() + " has " +
                        std::to_string(steps) + " flow steps");
  }
  for (const auto& c : used.counts)
    if (c.step > steps)
      throw configError(measuredPath + ": displaced-count record of flow step " + std::to_string(c.step) +
                        ", but " + base.file() + " has " + std::to_string(steps) + " flow steps");
}

void prepareCalibration(const config::Document& base, const MeasuredData& measured,
                        CalibrationOptions& o) {
  if (o.parameters.empty()) throw Error(ExitCode::Usage, "calibrate: give at least one --key KEY=LOWER:UPPER");
  std::set<std::string> seen;
  for (auto& p : o.parameters) {
    if (!seen.insert(p.key).second) throw Error(ExitCode::Usage, "calibrate: --key " + p.key + " given twice");
    checkParameter(p, base);
  }
  if (!algorithms().count(o.algorithm)) {
    std::string names;
    for (const auto& [n, a] : algorithms()) names += (names.empty() ? "" : ", ") + n;
    throw Error(ExitCode::Usage, "calibrate: unknown algorithm '" + o.algorithm + "' (expected one of: " + names + ")");
  }
  if (o.maxRuns < 1) throw Error(ExitCode::Usage, "calibrate: --max-runs must be at least 1");
  checkMeasuredForModel(base, measured, o.measuredPath, o.caseName, o.fit);
  // The config at the start values and at the bounds passes validation.
  std::vector<std::string> keys;
  std::vector<double> lo, hi, start;
  for (const auto& p : o.parameters) {
    keys.push_back(p.key);
    lo.push_back(p.lower);
    hi.push_back(p.upper);
    start.push_back(p.start);
  }
  for (const auto* v : {&start, &lo, &hi}) (void)coupling::readRunSettings(withValues(base, keys, *v));
  if (o.outDir.empty()) throw Error(ExitCode::Usage, "calibrate: --out DIR is required");
}

Misfit misfitOf(const std::string& runDir, const MeasuredData& measuredCase,
                const std::string& caseName, const std::vector<Quantity>& fit) {
  Misfit m;
  const MeasuredData used = recordsFor(measuredCase.only(caseName), fit);
  ExtractOptions eo = optionsLike(used, caseName);
  MeasuredData sim;
  try {
    sim = extractSimulated(runDir, eo);
    writeMeasured(sim, (fs::path(runDir) / "simulated.h5").string());
  } catch (const Error& e) {
    m.failure = e.what();
    return m;
  }
  CompareOptions co;
  co.defaultUncertainties = true;
  const Comparison c = compare(used, sim, co);
  if (!c.unmatched.empty()) {
    m.failure = std::to_string(c.unmatched.size()) + " measured record(s) without a simulated counterpart, e.g. " +
                c.unmatched.front();
    return m;
  }
  for (Quantity q : fit) {
    const Metrics* x = c.find(q);
    if (!x || !x->chi2) {
      m.failure = std::string("no chi-square for ") + quantityName(q);
      return m;
    }
    m.chi2 += *x->chi2;
    m.records += x->n;
    m.metrics.push_back(*x);
  }
  m.ok = true;
  return m;
}

CalibrationResult calibrate(const config::Document& base, const MeasuredData& measured,
                            const CalibrationOptions& o, ModelRunner& runner, std::ostream* table,
                            const std::atomic<bool>* stop) {
  CalibrationResult res;
  res.fit = o.fit;
  res.caseName = o.caseName;
  const std::size_t n = o.parameters.size();
  std::vector<std::string> keys;
  for (const auto& p : o.parameters) keys.push_back(p.key);
  std::error_code ec;
  fs::create_directories(fs::path(o.outDir) / "runs", ec);
  if (ec) throw ioError("cannot create " + o.outDir + "/runs: " + ec.message());

  if (table) {
    std::ostringstream h;
    h << "run";
    for (const auto& k : keys) h << "  " << k;
    h << "  chi2";
    for (Quantity q : o.fit) h << "  " << quantityName(q) << "_rmse[" << quantityUnit(q) << "]";
    h << "  exit  wall[s]";
    *table << h.str() << "\n";
  }
  auto toValues = [&](const std::vector<double>& t) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = o.parameters[i];
      v[i] = std::clamp(p.lower + t[i] * (p.upper - p.lower), p.lower, p.upper);
    }
    return v;
  };
  std::map<std::vector<double>, double> cache;  // scaled point -> objective
  double worst = 0;
  bool budgetGone = false;
  auto evaluate = [&](const std::vector<double>& t) -> double {
    if (auto it = cache.find(t); it != cache.end()) return it->second;
    if (static_cast<int>(res.runs.size()) >= o.maxRuns || (stop && *stop)) {
      budgetGone = true;
      throw nlopt::forced_stop();
    }
    CalibrationRun cr;
    cr.index = static_cast<int>(res.runs.size());
    cr.values = toValues(t);
    char name[16];
    std::snprintf(name, sizeof name, "%03d", cr.index);
    const std::string dir = (fs::path(o.outDir) / "runs" / name).string();
    fs::remove_all(dir, ec);
    cr.run = runner.run(withValues(base, keys, cr.values), dir);
    if (cr.run.exitCode == 0) {
      const Misfit m = misfitOf(dir, measured, o.caseName, o.fit);
      cr.ok = m.ok;
      cr.misfit = m.chi2;
      cr.metrics = m.metrics;
      cr.failure = m.failure;
      res.records = std::max(res.records, m.records);
    } else {
      cr.failure = "run failed (exit " + std::to_string(cr.run.exitCode) + "): " + cr.run.message;
    }
    double f;
    if (cr.ok) {
      f = cr.misfit;
      worst = std::max(worst, f);
    } else {
      // A failed evaluation counts as worse than any seen, so the optimiser moves away from it.
      f = std::max(2.0 * worst, 1e6);
    }
    if (table) {
      std::ostringstream l;
      l << name;
      for (double v : cr.values) l << "  " << fmt(v, 8);
      l << "  " << (cr.ok ? fmt(cr.misfit) : std::string("-"));
      for (Quantity q : o.fit) {
        auto it = std::find_if(cr.metrics.begin(), cr.metrics.end(), [&](const Metrics& m) { return m.quantity == q; });
        l << "  " << (it != cr.metrics.end() ? fmt(it->rmse) : std::string("-"));
      }
      l << "  " << cr.run.exitCode << "  " << fmt(cr.run.wallSeconds, 3);
      if (!cr.ok) l << "  (" << cr.failure << ")";
      *table << l.str() << std::endl;
    }
    res.runs.push_back(std::move(cr));
    cache[t] = f;
    return f;
  };

  std::vector<double> t0(n), lo(n, 0.0), hi(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = o.parameters[i];
    t0[i] = (p.start - p.lower) / (p.upper - p.lower);
  }
  // Run 000 is the start point: the misfit before.
  evaluate(t0);
  if (!res.runs.front().ok)
    throw Error(ExitCode::ChildFailed, "calibrate: the start run failed, nothing to fit from: " +
                                           res.runs.front().failure + " (see " + res.runs.front().run.dir + "/run.log)");
  nlopt::opt opt(algorithms().at(o.algorithm), static_cast<unsigned>(n));
  res.algorithm = opt.get_algorithm_name();
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_xtol_abs(o.xtol);
  opt.set_ftol_abs(o.ftol);
  opt.set_maxeval(o.maxRuns + 1);  // the cached start is one call
  std::vector<double> step(n);
  for (std::size_t i = 0; i < n; ++i) step[i] = std::min(o.initialStep, std::max(t0[i], 1.0 - t0[i]));
  opt.set_initial_step(step);
  // NLopt turns any exception of the objective into a bare "nlopt failure"; keep ours.
  struct Objective {
    decltype(evaluate)* f;
    std::exception_ptr error;
  } objective{&evaluate, nullptr};
  auto fn = [](const std::vector<double>& x, std::vector<double>&, void* data) {
    auto* obj = static_cast<Objective*>(data);
    try {
      return (*obj->f)(x);
    } catch (const nlopt::forced_stop&) {
      throw;
    } catch (...) {
      obj->error = std::current_exception();
      throw nlopt::forced_stop();
    }
  };
  opt.set_min_objective(fn, &objective);
  std::vector<double> t = t0;
  double fmin = 0;
  try {
    res.stopReason = stopText(opt.optimize(t, fmin));
  } catch (const nlopt::forced_stop&) {
    res.stopReason = stop && *stop ? "interrupted" : "run budget (--max-runs) used up";
  } catch (const nlopt::roundoff_limited&) {
    res.stopReason = "round-off limited (the misfit no longer changes measurably)";
  } catch (const std::invalid_argument& e) {
    throw Error(ExitCode::Internal, std::string("NLopt refused the problem: ") + e.what());
  }
  if (objective.error) std::rethrow_exception(objective.error);
  if (budgetGone && res.stopReason == "success") res.stopReason = "run budget (--max-runs) used up";
  if (static_cast<int>(res.runs.size()) >= o.maxRuns && res.stopReason == stopText(nlopt::MAXEVAL_REACHED))
    res.stopReason = "run budget (--max-runs) used up";
  res.best = 0;
  for (std::size_t i = 0; i < res.runs.size(); ++i)
    if (res.runs[i].ok && res.runs[i].misfit < res.runs[res.best].misfit) res.best = i;
  res.interrupted = stop && *stop;
  if (res.interrupted) res.stopReason = "interrupted";
  return res;
}

void writeCalibrationJson(const CalibrationResult& r, const CalibrationOptions& o,
                          const std::string& path) {
  std::ostringstream j;
  j << "{\n  \"format\": \"armorflow-calibration\",\n  \"version\": 1,\n";
  j << "  \"measured\": " << json(o.measuredPath) << ",\n  \"case\": " << json(r.caseName) << ",\n";
  j << "  \"fit\": [";
  for (std::size_t i = 0; i < r.fit.size(); ++i) j << (i ? ", " : "") << json(quantityName(r.fit[i]));
  j << "],\n  \"misfit\": \"chi2 = sum(((simulated - measured) / sigma)^2) over the fitted records\",\n";
  j << "  \"records\": " << r.records << ",\n";
  j << "  \"algorithm\": {\"name\": " << json(o.algorithm) << ", \"nlopt\": " << json(r.algorithm)
    << ", \"xtol\": " << json(o.xtol) << ", \"ftol\": " << json(o.ftol)
    << ", \"initial_step\": " << json(o.initialStep) << ", \"max_runs\": " << o.maxRuns
    << ", \"stop_reason\": " << json(r.stopReason) << "},\n";
  j << "  \"keys\": [\n";
  for (std::size_t i = 0; i < o.parameters.size(); ++i) {
    const auto& p = o.parameters[i];
    j << "    {\"key\": " << json(p.key) << ", \"unit\": " << json(p.unit) << ", \"lower\": " << json(p.lower)
      << ", \"upper\": " << json(p.upper) << ", \"start\": " << json(p.start)
      << ", \"fitted\": " << json(r.fitted().values[i]) << "}" << (i + 1 < o.parameters.size() ? "," : "") << "\n";
  }
  j << "  ],\n";
  auto runRef = [&](const CalibrationRun& c) {
    std::ostringstream s;
    s << "{\"run\": " << c.index << ", \"chi2\": " << (c.ok ? json(c.misfit) : "null")
      << ", \"reduced_chi2\": " << (c.ok && r.records ? json(c.misfit / static_cast<double>(r.records)) : "null")
      << ", \"metrics\": " << metricsJson(c.metrics) << "}";
    return s.str();
  };
  j << "  \"before\": " << runRef(r.start()) << ",\n";
  j << "  \"after\": " << runRef(r.fitted()) << ",\n";
  j << "  \"runs\": [\n";
  for (std::size_t i = 0; i < r.runs.size(); ++i) {
    const auto& c = r.runs[i];
    j << "    {\"run\": " << c.index << ", \"dir\": " << json(c.run.dir) << ", \"values\": {";
    for (std::size_t k = 0; k < c.values.size(); ++k)
      j << (k ? ", " : "") << json(o.parameters[k].key) << ": " << json(c.values[k]);
    j << "}, \"ok\": " << (c.ok ? "true" : "false") << ", \"chi2\": " << (c.ok ? json(c.misfit) : "null")
      << ", \"exit_code\": " << c.run.exitCode << ", \"wall_seconds\": " << json(c.run.wallSeconds)
      << ", \"failure\": " << json(c.failure) << ", \"metrics\": " << metricsJson(c.metrics) << "}"
      << (i + 1 < r.runs.size() ? "," : "") << "\n";
  }
  j << "  ]\n}\n";
  writeJsonFile(path, j.str());
}

}  // namespace armorflow::analysis
