#pragma once
// Synthetic measured data: the model run with one config key set to a chosen value, its
// simulated records written as measured data with the flume's measurement noise (for tests and
// demos of calibration and diagnosis; docs/calibration.md "Synthetic data").
//   probe means (speed and each component): + N(0, σ²), σ = sqrt((0.01 |v|)² + 0.025²) m/s
//   (ADV accuracy of the seed paper: 1 %, ± 2.5 cm/s), σ stated as the records' uncertainty;
//   fluctuations and counts are written without noise; particle series and height-difference
//   grids get noise only when asked (positionNoise, velocityNoise, heightNoise).
// The noise is seeded (std::mt19937_64, std::normal_distribution) and described in the file's
// root attributes (noise_model, noise_seed, noise_scale, synth_effect, synth_magnitude).
#include <cstdint>
#include <optional>
#include <string>

#include "armorflow/analysis/MeasuredData.hpp"
#include "armorflow/analysis/ModelRunner.hpp"
#include "armorflow/analysis/SimulatedRecords.hpp"
#include "armorflow/common/Config.hpp"

namespace armorflow::analysis {

struct SynthOptions {
  std::string effectKey;     // any number key of the schema (ParameterSpace.hpp), or the name of a
                             // candidate of the diagnosis catalogue (ModelExtensions.hpp), e.g.
                             // "added_mass", "drag_law=stokes", "instrument_gain"
  std::optional<double> magnitude;  // the key's value / the candidate's parameter (none: a
                                    // candidate without a parameter)
  std::uint64_t seed = 1;
  double noiseScale = 1.0;   // 0: no noise added (the uncertainty is still stated)
  // Particle series (tracking data): each position / velocity component + N(0, σ²), σ stated
  // as the series' uncertainty; 0 = no noise and no stated uncertainty (as before).
  double positionNoise = 0;  // m
  double velocityNoise = 0;  // m/s
  // Height-difference grids (laser scans): each point with data + N(0, σ²), σ stated as the
  // grids' uncertainty; 0 = no noise and no stated uncertainty.
  double heightNoise = 0;  // m
  std::string runDir;        // where the model runs
  std::string caseName;      // case name of the records ("" = run.name)
  ExtractOptions extract;    // which records (its caseName is replaced by the above)
};

// Adds the ADV noise to every probe mean and sets the uncertainty (exposed for tests).
void addProbeNoise(MeasuredData& d, std::uint64_t seed, double scale);

// Adds N(0, σ²) to every particle position (σ = positionSigma, m) and velocity (velocitySigma,
// m/s) component, times `scale`, and states σ as the series' uncertainties; a σ of 0 leaves that
// part alone. Drawn from std::mt19937_64(seed + 1), so the probe noise of a seed is unchanged.
void addParticleNoise(MeasuredData& d, std::uint64_t seed, double positionSigma, double velocitySigma,
                      double scale);

// Adds N(0, σ²) (σ = heightSigma, m, times `scale`) to every grid point with data and states σ as
// each grid's uncertainty; NaN points stay NaN. Drawn from std::mt19937_64(seed + 2), so the
// probe and particle noise of a seed are unchanged.
void addHeightNoise(MeasuredData& d, std::uint64_t seed, double heightSigma, double scale);

// Checks the key, runs the model, extracts and adds noise. Error(Config) for a bad key or value,
// Error(ChildFailed) with the run's message if the run fails.
MeasuredData synthesize(const config::Document& base, const SynthOptions& options,
                        ModelRunner& runner);

}  // namespace armorflow::analysis
