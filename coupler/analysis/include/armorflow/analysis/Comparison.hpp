#pragma once
// Measured against simulated, record by record (docs/measured-data.md "Comparison").
// Records are matched by key: probes by (case, step, probe name), counts by (case, step,
// threshold), grids by (case, step) and then point by point on the common lattice, particle
// series by (case, particle) with the simulated series interpolated linearly to the measured
// times. residual = simulated − measured. Per quantity:
//   bias = mean(r), RMSE = sqrt(mean(r²)); with uncertainties σ: bias/σ = mean(r/σ),
//   RMSE/σ = sqrt(mean((r/σ)²)), χ² = Σ (r/σ)², reduced χ² = χ²/n.
#include <optional>
#include <string>
#include <vector>

#include "armorflow/analysis/MeasuredData.hpp"

namespace armorflow::analysis {

// The quantities compared, each with its unit.
enum class Quantity {
  MeanSpeed,            // m/s
  MeanVelocity,         // m/s, each component one residual
  SpeedFluctuation,     // m/s
  VelocityFluctuation,  // m/s
  DisplacedCount,       // stones
  HeightDifference,     // m, per grid point
  ParticlePosition,     // m, per component and sample
  ParticleVelocity,     // m/s
};
const char* quantityName(Quantity q);  // "mean_speed", ...
const char* quantityUnit(Quantity q);
std::optional<Quantity> quantityFromName(const std::string& name);
std::string quantityNames();  // comma-separated, for messages

struct Residual {
  Quantity quantity;
  std::string record;  // e.g. "case A step 2 probe 030-080 u"
  double measured = 0, simulated = 0;
  double residual = 0;                 // simulated − measured
  std::optional<double> uncertainty;   // σ of the measured value
  // Where and when the value was measured (for residual patterns and plots, docs/diagnosis.md):
  int step = 0;                        // flow step (probes, counts, grids); 0 = none
  std::string location{};              // probe name or particle name; "" = none
  std::optional<V3> position{};        // m: the probe's, the grid point's (z NaN), the particle's
  std::optional<double> time{};        // s: particle samples
  std::optional<double> speed{};       // m/s: the measured mean speed (probes) or |v| (particles)
};

struct Metrics {
  Quantity quantity;
  std::size_t n = 0;
  double bias = 0, rmse = 0;               // in the quantity's unit
  std::optional<double> biasSigma, rmseSigma, chi2, reducedChi2;  // when every residual has σ
};

// Metrics of a list of residuals (all of one quantity). Empty list: n = 0, zeros.
Metrics metricsOf(Quantity q, const std::vector<Residual>& residuals);

struct CompareOptions {
  // Uncertainty used where the measured record states none (nullopt: none, so no σ-metrics):
  // probe means: ADV 1 % of the value and 2.5 cm/s combined in quadrature; counts: Poisson,
  // max(1, sqrt(N)). Used by the calibration so that χ² is defined for every record.
  bool defaultUncertainties = false;
};

struct Comparison {
  std::vector<Residual> residuals;
  std::vector<Metrics> metrics;         // one per quantity present, in enum order
  std::vector<std::string> unmatched;   // measured records without a simulated counterpart
  const Metrics* find(Quantity q) const;
};

Comparison compare(const MeasuredData& measured, const MeasuredData& simulated,
                   const CompareOptions& options = {});

// The ADV probe uncertainty of the flume (seed paper: accuracy 1 %, ± 2.5 cm/s):
// sqrt((0.01 |v|)² + 0.025²) m/s.
double advUncertainty(double value);

// A table of the metrics for people (one line per quantity).
std::string metricsTable(const Comparison& c);

}  // namespace armorflow::analysis
