// Metrics, residual patterns and the outputs of the diagnosis: residuals.csv, report.json,
// report.md and the plots (docs/diagnosis.md "Outputs").
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "DiagnosePlotsScript.hpp"
#include "DiagnosisPattern.hpp"
#include "JsonText.hpp"
#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::analysis {
namespace fs = std::filesystem;
namespace {

std::string fmt(double v, int prec = 4) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : (v < 0 ? "-inf" : "-");
  std::ostringstream o;
  o.precision(prec);
  o << v;
  return o.str();
}

std::string signedSigma(double z) {
  std::ostringstream o;
  o.precision(3);
  o << (z >= 0 ? "+" : "") << z << " sigma";
  return o.str();
}

std::string linesJson(const ResidualPattern& p) {
  std::ostringstream o;
  o << "[";
  for (std::size_t i = 0; i < p.lines.size(); ++i) o << (i ? ", " : "") << json(p.lines[i]);
  o << "]";
  return o.str();
}

const Metrics* find(const std::vector<Metrics>& ms, Quantity q) {
  for (const auto& m : ms)
    if (m.quantity == q) return &m;
  return nullptr;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= n;
  mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

std::string csvField(const std::string& s) {
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

std::string csvNumber(double v) { return std::isfinite(v) ? exactText(v) : ""; }

std::string parameterText(const CandidateResult& c) {
  if (!c.candidate.hasParameter()) return "(switch)";
  const auto& p = *c.candidate.parameter;
  std::ostringstream o;
  o << fmt(c.value, 5) << " +- " << fmt(c.sigma, 2) << (p.unit == "-" ? "" : " " + p.unit);
  return o.str();
}

}  // namespace

std::vector<Metrics> metricsFor(const DiagnosisResult& r, const std::vector<double>& predicted) {
  std::vector<Metrics> out;
  for (Quantity q : r.fit) {
    std::vector<Residual> rs;
    for (std::size_t i = 0; i < r.records.size(); ++i) {
      if (r.records[i].quantity != q) continue;
      Residual x = r.records[i];
      x.simulated = predicted[i];
      x.residual = predicted[i] - x.measured;
      rs.push_back(std::move(x));
    }
    if (!rs.empty()) out.push_back(metricsOf(q, rs));
  }
  return out;
}

ResidualPattern residualPattern(const DiagnosisResult& r, const std::vector<double>& predicted) {
  ResidualPattern p;
  const auto ms = metricsFor(r, predicted);
  for (const auto& m : ms) {
    std::ostringstream l;
    l << quantityName(m.quantity) << ": n = " << m.n << ", bias " << fmt(m.bias) << " "
      << quantityUnit(m.quantity) << " (" << signedSigma(m.biasSigma.value_or(0)) << "), RMSE "
      << fmt(m.rmse) << " " << quantityUnit(m.quantity) << " (" << fmt(m.rmseSigma.value_or(0), 3)
      << " sigma)";
    p.lines.push_back(l.str());
    // Per flow step.
    std::map<int, std::pair<double, int>> bySteps;
    for (std::size_t i = 0; i < r.records.size(); ++i) {
      const auto& x = r.records[i];
      if (x.quantity != m.quantity || x.step <= 0) continue;
      auto& s = bySteps[x.step];
      s.first += (predicted[i] - x.measured) / *x.uncertainty;
      s.second += 1;
    }
    if (bySteps.size() > 1) {
      std::ostringstream s;
      s << "  by flow step (mean residual / sigma):";
      for (const auto& [step, v] : bySteps)
        s << " step " << step << " " << signedSigma(v.first / v.second) << " (n = " << v.second
          << ");";
      p.lines.push_back(s.str());
    }
    // Trends.
    struct Axis {
      const char* name;
      std::function<std::optional<double>(const Residual&)> get;
    };
    const double zBed = r.zBed;
    const std::vector<Axis> axes{
        {"position x along the flow",
         [](const Residual& x) -> std::optional<double> {
           return x.position ? std::optional<double>((*x.position)[0]) : std::nullopt;
         }},
        {"height above the bed",
         [zBed](const Residual& x) -> std::optional<double> {
           if (!x.position || std::isnan((*x.position)[2])) return std::nullopt;
           return (*x.position)[2] - zBed;
         }},
        {"measured speed", [](const Residual& x) { return x.speed; }},
        {"time", [](const Residual& x) { return x.time; }},
        {"flow step",
         [](const Residual& x) -> std::optional<double> {
           return x.step > 0 ? std::optional<double>(x.step) : std::nullopt;
         }},
    };
    for (const auto& a : axes) {
      std::vector<double> xs, zs;
      for (std::size_t i = 0; i < r.records.size(); ++i) {
        const auto& x = r.records[i];
        if (x.quantity != m.quantity) continue;
        const auto v = a.get(x);
        if (!v || !std::isfinite(*v)) continue;
        xs.push_back(*v);
        zs.push_back((predicted[i] - x.measured) / *x.uncertainty);
      }
      if (xs.size() < 4) continue;
      const double c = pearson(xs, zs);
      if (std::fabs(c) >= 0.5) {
        std::ostringstream t;
        t << "  residual / sigma " << (c > 0 ? "rises" : "falls") << " with " << a.name
          << " (Pearson r = " << fmt(c, 3) << ", n = " << xs.size() << ")";
        p.lines.push_back(t.str());
      }
    }
    // Largest residuals.
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < r.records.size(); ++i)
      if (r.records[i].quantity == m.quantity) idx.push_back(i);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
      return std::fabs((predicted[a] - r.records[a].measured) / *r.records[a].uncertainty) >
             std::fabs((predicted[b] - r.records[b].measured) / *r.records[b].uncertainty);
    });
    for (std::size_t k = 0; k < std::min<std::size_t>(3, idx.size()); ++k) {
      const auto& x = r.records[idx[k]];
      const double z = (predicted[idx[k]] - x.measured) / *x.uncertainty;
      if (std::fabs(z) < 2) break;
      std::ostringstream t;
      t << "  large: " << x.record << " " << signedSigma(z) << " (measured " << fmt(x.measured)
        << ", simulated " << fmt(predicted[idx[k]]) << " " << quantityUnit(x.quantity) << ")";
      p.lines.push_back(t.str());
    }
  }
  return p;
}

void writeResidualsCsv(const DiagnosisResult& r, const std::string& path) {
  std::ofstream out(path);
  out << "quantity,unit,record,group,fold,step,location,x,y,z,height,speed,time,measured,sigma,"
         "baseline,"
         "baseline_z,heldout,heldout_z,extended,extended_z\n";
  const CandidateResult* chosen =
      r.chosen >= 0 ? &r.candidates[static_cast<std::size_t>(r.chosen)] : nullptr;
  for (std::size_t i = 0; i < r.records.size(); ++i) {
    const Residual& x = r.records[i];
    const double s = *x.uncertainty;
    const double nan = std::nan("");
    const double held = chosen && !chosen->heldOut.empty() ? chosen->heldOut[i] : nan;
    const double ext = r.extendedOk ? r.extended[i] : nan;
    const V3 pos = x.position.value_or(V3{nan, nan, nan});
    out << quantityName(x.quantity) << "," << quantityUnit(x.quantity) << "," << csvField(x.record)
        << "," << csvField(r.groupOf[i]) << "," << r.set.fold[i] << "," << x.step << ","
        << csvField(x.location) << "," << csvNumber(pos[0]) << "," << csvNumber(pos[1]) << ","
        << csvNumber(pos[2]) << "," << csvNumber(pos[2] - r.zBed) << ","
        << csvNumber(x.speed.value_or(nan)) << "," << csvNumber(x.time.value_or(nan)) << ","
        << csvNumber(x.measured) << "," << csvNumber(s) << "," << csvNumber(r.baseline[i]) << ","
        << csvNumber((r.baseline[i] - x.measured) / s) << "," << csvNumber(held) << ","
        << csvNumber((held - x.measured) / s) << "," << csvNumber(ext) << ","
        << csvNumber((ext - x.measured) / s) << "\n";
  }
  if (!out) throw ioError("cannot write " + path);
}

void writeDiagnosisJson(const DiagnosisResult& r, const DiagnosisOptions& o,
                        const std::string& path) {
  std::ostringstream j;
  const double n = static_cast<double>(r.set.size());
  const CandidateResult* chosen =
      r.chosen >= 0 ? &r.candidates[static_cast<std::size_t>(r.chosen)] : nullptr;
  j << "{\n  \"format\": \"armorflow-diagnosis\",\n  \"version\": 1,\n";
  j << "  \"config\": " << json(o.configPath) << ",\n  \"measured\": " << json(o.measuredPath)
    << ",\n";
  j << "  \"case\": " << json(r.caseName) << ",\n  \"quantities\": [";
  for (std::size_t i = 0; i < r.fit.size(); ++i)
    j << (i ? ", " : "") << json(quantityName(r.fit[i]));
  j << "],\n  \"records\": " << r.set.size()
    << ",\n  \"particle_samples_not_compared\": " << r.skippedSamples << ",\n";
  j << "  \"misfit\": \"chi2 = sum(((simulated - measured) / sigma)^2), sigma the stated "
       "uncertainty (probe "
       "means without one: ADV 1 % and 0.025 m/s; counts: max(1, sqrt N))\",\n";
  j << "  \"cross_validation\": {\"folds\": " << r.set.folds
    << ", \"time_blocks\": " << o.timeBlocks
    << ", \"groups\": \"probe record (all its values), counts of a step, grid of a step, time "
       "block of a particle "
       "series; fold = group index mod folds\"},\n";
  j << "  \"test\": {\"alpha\": " << json(o.alpha) << ", \"candidates_tested\": " << r.tested
    << ", \"threshold_1dof\": " << json(r.threshold1) << ", \"threshold_2dof\": "
    << json(r.tested > 0 ? chiSquareQuantile(1 - o.alpha / r.tested, 2) : std::nan(""))
    << ", \"ambiguity\": " << json(o.ambiguity) << "},\n";
  j << "  \"baseline\": {\"chi2\": " << json(r.chi2Base)
    << ", \"reduced_chi2\": " << json(n > 0 ? r.chi2Base / n : 0)
    << ", \"p_value\": " << json(r.pBase) << ", \"metrics\": " << metricsJson(r.baseMetrics, "  ")
    << ",\n    \"pattern\": " << linesJson(r.basePattern) << "},\n";
  j << "  \"status\": " << json(r.status) << ",\n";
  j << "  \"verdict\": " << json(r.verdict) << ",\n";
  const bool confident = r.status == "cause";
  j << "  \"confident\": " << jsonBool(confident) << ",\n";
  j << "  \"cause\": " << (chosen ? json(chosen->candidate.cause) : "null") << ",\n";
  j << "  \"candidate\": " << (chosen ? json(chosen->candidate.name) : "null") << ",\n";
  j << "  \"tied_with\": [";
  for (std::size_t k = 0; k < r.tied.size(); ++k) {
    const CandidateResult& t = r.candidates[static_cast<std::size_t>(r.tied[k])];
    j << (k ? ", " : "") << "{\"name\": " << json(t.candidate.name)
      << ", \"cause\": " << json(t.candidate.cause)
      << ", \"magnitude\": " << (t.candidate.hasParameter() ? json(t.value) : "null")
      << ", \"held_out_chi2\": " << json(t.heldOutChi2) << ", \"vuong\": " << json(r.vuong[k])
      << "}";
  }
  j << "],\n";
  j << "  \"magnitude\": "
    << (chosen && chosen->candidate.hasParameter() ? json(chosen->value) : "null") << ",\n";
  j << "  \"uncertainty\": "
    << (chosen && chosen->candidate.hasParameter() ? json(chosen->sigma) : "null") << ",\n";
  j << "  \"unit\": "
    << (chosen && chosen->candidate.hasParameter() ? json(chosen->candidate.parameter->unit)
                                                   : "null")
    << ",\n";
  j << "  \"gain\": ";
  if (chosen) {
    j << "{\"chi2_before\": " << json(r.chi2Base)
      << ", \"chi2_held_out_after\": " << json(chosen->heldOutChi2)
      << ", \"chi2_fit_after\": " << json(chosen->chi2)
      << ", \"chi2_rerun_after\": " << (r.extendedOk ? json(chiSquare(r.set, r.extended)) : "null")
      << ",\n    \"extended_config\": " << json(r.extendedConfig)
      << ", \"rerun\": " << json(r.extendedRunDir) << ", \"rerun_ok\": " << jsonBool(r.extendedOk)
      << ", \"rerun_failure\": " << json(r.extendedFailure) << ",\n    \"per_quantity\": {";
    for (std::size_t i = 0; i < r.baseMetrics.size(); ++i) {
      const Metrics& b = r.baseMetrics[i];
      const Metrics* h = find(r.heldOutMetrics, b.quantity);
      const Metrics* e = find(r.extendedMetrics, b.quantity);
      j << (i ? "," : "") << "\n      " << json(quantityName(b.quantity))
        << ": {\"unit\": " << json(quantityUnit(b.quantity)) << ", \"n\": " << b.n
        << ", \"rmse_before\": " << json(b.rmse)
        << ", \"rmse_held_out_after\": " << (h ? json(h->rmse) : "null")
        << ", \"rmse_rerun_after\": " << (e ? json(e->rmse) : "null")
        << ", \"rmse_sigma_before\": " << json(b.rmseSigma)
        << ", \"rmse_sigma_held_out_after\": " << (h ? json(h->rmseSigma) : "null")
        << ", \"rmse_sigma_rerun_after\": " << (e ? json(e->rmseSigma) : "null")
        << ", \"bias_before\": " << json(b.bias)
        << ", \"bias_held_out_after\": " << (h ? json(h->bias) : "null")
        << ", \"bias_rerun_after\": " << (e ? json(e->bias) : "null")
        << ", \"chi2_before\": " << json(b.chi2)
        << ", \"chi2_held_out_after\": " << (h ? json(h->chi2) : "null")
        << ", \"chi2_rerun_after\": " << (e ? json(e->chi2) : "null") << "}";
    }
    j << "\n    },\n    \"pattern_after\": " << linesJson(r.extendedPattern) << "},\n";
  } else {
    j << "null,\n";
  }
  j << "  \"candidates\": [\n";
  for (std::size_t i = 0; i < r.candidates.size(); ++i) {
    const CandidateResult& c = r.candidates[i];
    const Candidate& d = c.candidate;
    j << "    {\"rank\": " << (i + 1) << ", \"name\": " << json(d.name)
      << ", \"family\": " << json(d.family)
      << ", \"kind\": " << json(d.kind == ExtensionKind::Instrument ? "instrument" : "model option")
      << ", \"cause\": " << json(d.cause) << ", \"keys\": [";
    for (std::size_t k = 0; k < d.keys.size(); ++k) j << (k ? ", " : "") << json(d.keys[k]);
    j << "], \"summary\": " << json(d.summary) << ",\n     \"state\": " << json(c.state)
      << ", \"note\": " << json(c.note) << ", \"dof\": " << d.degreesOfFreedom()
      << ", \"runs\": " << c.runs << ", \"sensitivity_sigma\": " << json(c.sensitivity)
      << ", \"predicted_gain\": " << json(c.predictedGain);
    if (d.hasParameter()) {
      const auto& p = *d.parameter;
      j << ",\n     \"parameter\": {\"key\": " << json(p.key) << ", \"unit\": " << json(p.unit)
        << ", \"lower\": " << json(p.lower) << ", \"upper\": " << json(p.upper)
        << ", \"neutral\": " << json(p.neutral) << ", \"start\": " << json(p.start) << "}";
    }
    if (c.scored) {
      j << ",\n     \"scored\": true, \"value\": " << (d.hasParameter() ? json(c.value) : "null")
        << ", \"uncertainty\": " << (d.hasParameter() ? json(c.sigma) : "null")
        << ", \"cv_spread\": " << (d.hasParameter() ? json(c.cvSpread) : "null")
        << ", \"at_bound\": " << jsonBool(c.atBound) << ", \"chi2\": " << json(c.chi2)
        << ", \"delta_chi2\": " << json(c.deltaChi2) << ", \"lr_p_value\": " << json(c.lrPValue)
        << ", \"aic\": " << json(c.aic) << ", \"bic\": " << json(c.bic)
        << ", \"held_out_chi2\": " << json(c.heldOutChi2)
        << ", \"held_out_gain\": " << json(r.chi2Base - c.heldOutChi2)
        << ", \"fit_p_value\": " << json(c.fitPValue)
        << ", \"significant\": " << jsonBool(c.significant);
      j << ", \"fold_values\": [";
      for (std::size_t k = 0; k < c.foldValues.size(); ++k)
        j << (k ? ", " : "") << json(c.foldValues[k]);
      j << "]";
    } else {
      j << ",\n     \"scored\": false";
    }
    j << ", \"evaluated\": [";
    for (std::size_t k = 0; k < c.evaluated.size(); ++k)
      j << (k ? ", " : "") << "[" << json(c.evaluated[k].first) << ", "
        << json(c.evaluated[k].second) << "]";
    j << "]}" << (i + 1 < r.candidates.size() ? "," : "") << "\n";
  }
  j << "  ],\n  \"runs\": {\"made\": " << r.runsMade << ", \"reused\": " << r.runsReused
    << ", \"wall_seconds\": " << json(r.wallSeconds)
    << ", \"interrupted\": " << jsonBool(r.interrupted) << "}\n}\n";
  writeJsonFile(path, j.str());
}

void writeDiagnosisMarkdown(const DiagnosisResult& r, const DiagnosisOptions& o,
                            const std::string& path) {
  std::ostringstream m;
  const double n = static_cast<double>(r.set.size());
  const CandidateResult* chosen =
      r.chosen >= 0 ? &r.candidates[static_cast<std::size_t>(r.chosen)] : nullptr;
  m << "# Diagnosis of " << o.configPath << "\n\n";
  m << "Measured: `" << o.measuredPath << "`, case `" << r.caseName << "`; " << r.set.size()
    << " records with a stated uncertainty (";
  for (std::size_t i = 0; i < r.fit.size(); ++i) m << (i ? ", " : "") << quantityName(r.fit[i]);
  m << "); residual = simulated - measured; chi2 = sum((residual / sigma)^2).";
  if (r.skippedSamples > 0)
    m << " " << r.skippedSamples
      << " measured particle samples lie outside the baseline run's time span and are "
      << "not compared.";
  m << "\n\n";
  m << "## Verdict: " << r.status << "\n\n" << r.verdict << "\n\n";
  if (chosen) {
    m << "| | chi2 | chi2 / n |\n|---|---|---|\n";
    m << "| baseline | " << fmt(r.chi2Base) << " | " << fmt(r.chi2Base / n) << " |\n";
    m << "| " << chosen->candidate.name << ", held out (cross-validated) | "
      << fmt(chosen->heldOutChi2) << " | " << fmt(chosen->heldOutChi2 / n) << " |\n";
    m << "| " << chosen->candidate.name << ", fitted (in sample) | " << fmt(chosen->chi2) << " | "
      << fmt(chosen->chi2 / n) << " |\n";
    if (r.extendedOk)
      m << "| extended config, rerun | " << fmt(chiSquare(r.set, r.extended)) << " | "
        << fmt(chiSquare(r.set, r.extended) / n) << " |\n";
    m << "\n";
    if (chosen->candidate.hasParameter())
      m << "Fitted " << chosen->candidate.parameter->key << " = " << fmt(chosen->value, 6) << " +- "
        << fmt(chosen->sigma, 3)
        << (chosen->candidate.parameter->unit == "-" ? "" : " " + chosen->candidate.parameter->unit)
        << " (curvature of chi2; spread of the " << chosen->foldValues.size() << " fold fits "
        << fmt(chosen->cvSpread, 3) << ").\n\n";
    m << "Extended config: `" << r.extendedConfig << "`"
      << (r.extendedRunDir.empty()
              ? std::string(" (no rerun: the candidate changes no config key)")
              : ", rerun in `" + r.extendedRunDir + "`" +
                    (r.extendedOk ? std::string() : " (failed: " + r.extendedFailure + ")"))
      << ".\n\n";
  }
  m << "## Aggregate metrics\n\n| quantity | n | bias | RMSE | bias/sigma | RMSE/sigma | RMSE held "
       "out after | "
       "RMSE rerun after |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& b : r.baseMetrics) {
    const Metrics* h = find(r.heldOutMetrics, b.quantity);
    const Metrics* e = find(r.extendedMetrics, b.quantity);
    const std::string u = quantityUnit(b.quantity);
    m << "| " << quantityName(b.quantity) << " | " << b.n << " | " << fmt(b.bias) << " " << u
      << " | " << fmt(b.rmse) << " " << u << " | " << fmt(b.biasSigma.value_or(0)) << " | "
      << fmt(b.rmseSigma.value_or(0)) << " | " << (h ? fmt(h->rmse) + " " + u : "-") << " | "
      << (e ? fmt(e->rmse) + " " + u : "-") << " |\n";
  }
  m << "\nResidual pattern of the baseline:\n\n";
  for (const auto& l : r.basePattern.lines) m << "    " << l << "\n";
  if (!r.extendedPattern.lines.empty()) {
    m << "\nof the extended model (rerun):\n\n";
    for (const auto& l : r.extendedPattern.lines) m << "    " << l << "\n";
  }
  // Per probe (the seed paper's fig. 9: measured and simulated velocity per probe).
  bool probes = false;
  for (const auto& x : r.records)
    probes = probes || x.quantity == Quantity::MeanSpeed || x.quantity == Quantity::MeanVelocity;
  if (probes) {
    m << "\n## Probe records\n\n| step | probe | value | measured | sigma | baseline | "
         "residual/sigma | extended | "
         "residual/sigma |\n|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < r.records.size(); ++i) {
      const auto& x = r.records[i];
      if (x.quantity != Quantity::MeanSpeed && x.quantity != Quantity::MeanVelocity) continue;
      const std::string comp = x.record.substr(x.record.rfind(' ') + 1);
      const double s = *x.uncertainty;
      m << "| " << x.step << " | " << x.location << " | " << comp << " | " << fmt(x.measured)
        << " | " << fmt(s, 3) << " | " << fmt(r.baseline[i]) << " | "
        << fmt((r.baseline[i] - x.measured) / s, 3) << " | "
        << (r.extendedOk ? fmt(r.extended[i]) : "-") << " | "
        << (r.extendedOk ? fmt((r.extended[i] - x.measured) / s, 3) : "-") << " |\n";
    }
  }
  m << "\n## Candidates\n\nTested " << r.tested
    << " candidates; significant when chi2_0 - chi2 exceeds the chi-square "
    << "quantile at 1 - alpha/" << r.tested << " (alpha = " << o.alpha << "; " << fmt(r.threshold1)
    << " for 1 degree of freedom) and the held-out chi2 is below the baseline's. k = degrees of "
       "freedom (a switch "
       "counts 1).\n\n";
  m << "| rank | candidate | state | k | value | chi2 | held-out chi2 | delta chi2 | LR p | AIC | "
       "BIC | fit p | "
       "significant | note |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < r.candidates.size(); ++i) {
    const auto& c = r.candidates[i];
    m << "| " << i + 1 << " | `" << c.candidate.name << "` | " << c.state << " | "
      << c.candidate.degreesOfFreedom() << " | ";
    if (c.scored) {
      m << parameterText(c) << " | " << fmt(c.chi2) << " | " << fmt(c.heldOutChi2) << " | "
        << fmt(c.deltaChi2) << " | " << fmt(c.lrPValue, 3) << " | " << fmt(c.aic) << " | "
        << fmt(c.bic) << " | " << fmt(c.fitPValue, 3) << " | " << (c.significant ? "yes" : "no")
        << " | ";
    } else {
      m << "- | - | - | "
        << (c.state == "screened" ? "predicted " + fmt(c.predictedGain) : std::string("-"))
        << " | - | - | - | - | - | ";
    }
    std::string note = c.note;
    if (c.state == "insensitive")
      note = "no record changes by more than " + fmt(c.sensitivity, 2) +
             " sigma over the bounds: it cannot act on these records";
    m << note << " |\n";
  }
  m << "\n## Plots\n\n";
  bool any = false;
  for (const char* p :
       {"measured_vs_simulated.png", "residuals_per_probe.png", "residuals_vs_position.png",
        "residuals_vs_height.png", "residuals_vs_velocity.png", "residuals_vs_time.png"}) {
    if (!fs::exists(fs::path(o.outDir) / "plots" / p)) continue;
    m << "![" << p << "](plots/" << p << ")\n\n";
    any = true;
  }
  if (!any) m << "(none made: see the command's output)\n\n";
  m << "## Runs\n\n"
    << r.runsMade << " model runs made, " << r.runsReused << " reused from the cache, "
    << fmt(r.wallSeconds)
    << " s wall. Every record with its values: `residuals.csv`; machine-readable: "
       "`report.json`.\n";
  std::ofstream out(path);
  out << m.str();
  if (!out) throw ioError("cannot write " + path);
}

std::string makeDiagnosisPlots(const std::string& dir, const std::string& python) {
  const std::string script = (fs::path(dir) / "plot_diagnosis.py").string();
  {
    std::ofstream out(script);
    out << kDiagnosePlotsScript;
    if (!out) return "cannot write " + script;
  }
  if (!fs::exists(python)) return python + " not found (plots need python3 with matplotlib)";
  const std::string log = (fs::path(dir) / "plots.log").string();
  std::vector<std::string> argv{python, script, dir};
  std::vector<char*> a;
  for (auto& x : argv) a.push_back(x.data());
  a.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) return "cannot start " + python;
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    ::execv(a[0], a.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log);
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty()) last = line;
    return "the plot script failed (" + log + "): " + last;
  }
  return "";
}

}  // namespace armorflow::analysis
