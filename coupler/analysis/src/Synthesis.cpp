#include "armorflow/analysis/Synthesis.hpp"

#include <cmath>
#include <filesystem>
#include <random>

#include "armorflow/analysis/Comparison.hpp"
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

MeasuredData synthesize(const config::Document& base, const SynthOptions& o, ModelRunner& runner) {
  (void)checkValue(o.effectKey, o.magnitude, base);
  if (!(o.noiseScale >= 0)) throw Error(ExitCode::Usage, "synth: --noise-scale must be >= 0");
  const config::Document doc = withValues(base, {o.effectKey}, {o.magnitude});
  const auto settings = coupling::readRunSettings(doc);
  ExtractOptions eo = o.extract;
  eo.caseName = o.caseName.empty() ? settings.name : o.caseName;
  if (o.runDir.empty()) throw Error(ExitCode::Usage, "synth: no run directory");
  std::error_code ec;
  std::filesystem::remove_all(o.runDir, ec);
  const ModelRun r = runner.run(doc, o.runDir);
  if (r.exitCode != 0)
    throw Error(ExitCode::ChildFailed, "synth: the run with " + o.effectKey + " = " + exactText(o.magnitude) +
                                           " failed (exit " + std::to_string(r.exitCode) + "): " + r.message +
                                           " (see " + o.runDir + "/run.log)");
  MeasuredData d = extractSimulated(o.runDir, eo);
  addProbeNoise(d, o.seed, o.noiseScale);
  d.source = "synthetic: armorflow synth " + base.file() + " --effect " + o.effectKey + " --magnitude " +
             exactText(o.magnitude) + " (run " + o.runDir + ")";
  d.notes.erase("definitions");
  d.notes["synth_effect"] = o.effectKey;
  d.notes["synth_magnitude"] = exactText(o.magnitude);
  d.notes["noise_seed"] = std::to_string(o.seed);
  d.notes["noise_scale"] = exactText(o.noiseScale);
  d.notes["noise_model"] =
      "probe means (speed and each component) + noise_scale * N(0, sigma^2), sigma = "
      "sqrt((0.01 |v|)^2 + (0.025 m/s)^2) (ADV: 1 %, +-2.5 cm/s), |v| the record's mean speed; "
      "std::mt19937_64(noise_seed) with std::normal_distribution; fluctuations, counts, grids and "
      "particle series without noise";
  return d;
}

}  // namespace armorflow::analysis
