#include "armorflow/analysis/Synthesis.hpp"

#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

#include "armorflow/analysis/Comparison.hpp"
#include "armorflow/analysis/ModelExtensions.hpp"
#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

namespace armorflow::analysis {

void addProbeNoise(MeasuredData& d, std::uint64_t seed, double scale) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (auto& p : d.probes) {
    // One σ per record (the records' uncertainty): that of the speed if given, else of |mean|.
    double ref = 0;
    if (p.meanSpeed) {
      ref = *p.meanSpeed;
    } else if (p.meanVelocity) {
      const auto& v = *p.meanVelocity;
      ref = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }
    const double sigma = advUncertainty(ref);
    if (p.meanVelocity)
      for (auto& c : *p.meanVelocity) c += scale * sigma * normal(rng);
    if (p.meanSpeed) p.meanSpeed = std::fabs(*p.meanSpeed + scale * sigma * normal(rng));
    p.uncertainty = sigma;
  }
}

void addParticleNoise(MeasuredData& d, std::uint64_t seed, double positionSigma, double velocitySigma,
                      double scale) {
  std::mt19937_64 rng(seed + 1);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (auto& s : d.particles) {
    if (positionSigma > 0) {
      for (auto& p : s.position)
        for (auto& c : p) c += scale * positionSigma * normal(rng);
      s.positionUncertainty = positionSigma;
    }
    if (velocitySigma > 0 && !s.velocity.empty()) {
      for (auto& v : s.velocity)
        for (auto& c : v) c += scale * velocitySigma * normal(rng);
      s.velocityUncertainty = velocitySigma;
    }
  }
}

void addHeightNoise(MeasuredData& d, std::uint64_t seed, double heightSigma, double scale) {
  if (!(heightSigma > 0)) return;
  std::mt19937_64 rng(seed + 2);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (auto& g : d.heightDifferences) {
    for (auto& v : g.values)
      if (!std::isnan(v)) v += scale * heightSigma * normal(rng);
    g.uncertainty = heightSigma;
  }
}

namespace {

// Applies an instrument candidate to the probe means of simulated records.
void applyInstrument(MeasuredData& d, const Candidate& c, double b) {
  for (auto& p : d.probes) {
    if (p.meanSpeed) p.meanSpeed = std::fabs(c.transform(Quantity::MeanSpeed, *p.meanSpeed, b));
    if (p.meanVelocity)
      for (auto& v : *p.meanVelocity) v = c.transform(Quantity::MeanVelocity, v, b);
  }
}

}  // namespace

MeasuredData synthesize(const config::Document& base, const SynthOptions& o, ModelRunner& runner) {
  if (!(o.noiseScale >= 0)) throw Error(ExitCode::Usage, "synth: --noise-scale must be >= 0");
  if (!(o.positionNoise >= 0) || !(o.velocityNoise >= 0) || !(o.heightNoise >= 0))
    throw Error(ExitCode::Usage,
                "synth: --position-noise, --velocity-noise and --height-noise must be >= 0");
  // The effect: a catalogue candidate (no '.' in its name) or a number key.
  const std::vector<Candidate> catalogue = candidatesFor(base);
  const Candidate* candidate = findCandidate(catalogue, o.effectKey);
  std::string magnitudeText = o.magnitude ? exactText(*o.magnitude) : std::string("(none)");
  config::Document doc = base;
  if (candidate) {
    if (!candidate->notApplicable.empty())
      throw configError("synth: --effect " + o.effectKey + " cannot act in " + base.file() + ": " +
                        candidate->notApplicable);
    if (candidate->hasParameter()) {
      const auto& p = *candidate->parameter;
      if (!o.magnitude)
        throw Error(ExitCode::Usage, "synth: --effect " + o.effectKey + " needs --magnitude (" + p.key + " in [" +
                                         exactText(p.lower) + ", " + exactText(p.upper) + "] " + p.unit + ")");
      if (!std::isfinite(*o.magnitude) || *o.magnitude < p.lower || *o.magnitude > p.upper)
        throw configError("synth: --effect " + o.effectKey + " --magnitude " + magnitudeText + ": outside [" +
                          exactText(p.lower) + ", " + exactText(p.upper) + "] " + p.unit + " (" + p.key + ")");
    } else if (o.magnitude) {
      throw Error(ExitCode::Usage, "synth: --effect " + o.effectKey + " is a switch without a parameter; omit --magnitude");
    }
    if (candidate->kind == ExtensionKind::ModelOption) doc = candidate->apply(base, o.magnitude.value_or(0.0));
  } else {
    if (o.effectKey.find('.') == std::string::npos)
      throw configError("synth: --effect '" + o.effectKey +
                        "' is neither a config key nor a candidate of the diagnosis catalogue for " + base.file() +
                        " (candidates: " + candidateNames(catalogue) + ")");
    if (!o.magnitude) throw Error(ExitCode::Usage, "synth: --effect " + o.effectKey + " needs --magnitude");
    (void)checkValue(o.effectKey, *o.magnitude, base);
    doc = withValues(base, {o.effectKey}, {*o.magnitude});
  }
  const auto settings = coupling::readRunSettings(doc);
  ExtractOptions eo = o.extract;
  eo.caseName = o.caseName.empty() ? settings.name : o.caseName;
  if (o.runDir.empty()) throw Error(ExitCode::Usage, "synth: no run directory");
  std::error_code ec;
  std::filesystem::remove_all(o.runDir, ec);
  const ModelRun r = runner.run(doc, o.runDir);
  if (r.exitCode != 0)
    throw Error(ExitCode::ChildFailed, "synth: the run with " + o.effectKey + " = " + magnitudeText +
                                           " failed (exit " + std::to_string(r.exitCode) + "): " + r.message +
                                           " (see " + o.runDir + "/run.log)");
  MeasuredData d = extractSimulated(o.runDir, eo);
  if (candidate && candidate->kind == ExtensionKind::Instrument) applyInstrument(d, *candidate, *o.magnitude);
  addProbeNoise(d, o.seed, o.noiseScale);
  addParticleNoise(d, o.seed, o.positionNoise, o.velocityNoise, o.noiseScale);
  addHeightNoise(d, o.seed, o.heightNoise, o.noiseScale);
  d.source = "synthetic: armorflow synth " + base.file() + " --effect " + o.effectKey +
             (o.magnitude ? " --magnitude " + magnitudeText : std::string()) + " (run " + o.runDir + ")";
  d.notes.erase("definitions");
  d.notes["synth_effect"] = o.effectKey;
  d.notes["synth_magnitude"] = magnitudeText;
  d.notes["noise_seed"] = std::to_string(o.seed);
  d.notes["noise_scale"] = exactText(o.noiseScale);
  d.notes["noise_model"] =
      "probe means (speed and each component) + noise_scale * N(0, sigma^2), sigma = "
      "sqrt((0.01 |v|)^2 + (0.025 m/s)^2) (ADV: 1 %, +-2.5 cm/s), |v| the record's mean speed; "
      "std::mt19937_64(noise_seed) with std::normal_distribution; fluctuations, counts, grids and "
      "particle series without noise unless particle_noise_model or height_noise_model says "
      "otherwise";
  if (o.positionNoise > 0 || o.velocityNoise > 0) {
    std::ostringstream m;
    m << "particle positions + noise_scale * N(0, (" << exactText(o.positionNoise)
      << " m)^2) and velocities + noise_scale * N(0, (" << exactText(o.velocityNoise)
      << " m/s)^2) per component (0: none), the sigmas stated as the series' uncertainties; "
         "std::mt19937_64(noise_seed + 1) with std::normal_distribution";
    d.notes["particle_noise_model"] = m.str();
  }
  if (o.heightNoise > 0) {
    std::ostringstream m;
    m << "height differences + noise_scale * N(0, (" << exactText(o.heightNoise)
      << " m)^2) at every point with data, the sigma stated as the grids' uncertainty; "
         "std::mt19937_64(noise_seed + 2) with std::normal_distribution";
    d.notes["height_noise_model"] = m.str();
  }
  return d;
}

}  // namespace armorflow::analysis
