#pragma once
// The diagnosis (docs/diagnosis.md): what the configured model gets wrong against measured
// records, and which candidate of the catalogue (ModelExtensions.hpp) explains it.
//
//  1. baseline: one run of the config; residuals of every record with a stated (or default)
//     uncertainty; chi2_0 and its p-value for n records.
//  2. screening: one run per switch or parameter candidate (two for a switch with a parameter);
//     the sensitivity of the records and, for a parameter, the linearised (Gauss-Newton) gain
//     in chi2. Instrument candidates need no run.
//  3. fit: the most promising parameter candidates (at most maxFits) by a bounded 1-D search on
//     a monotone cubic surrogate of the runs, each new run where the surrogate puts the
//     minimum (Gauss-Newton steps beyond the runs), until it moves by less than its tolerance.
//  4. scores: held-out chi2 by cross-validation over folds of record groups (probe records,
//     count and grid steps, time blocks of particle series), the likelihood-ratio gain
//     chi2_0 - chi2_min against the chi-square quantile at alpha / M (M candidates tested), AIC,
//     BIC, and the adequacy of the extended model (p-value of chi2_min for n - k).
//  5. verdict: "cause", "ambiguous" (another adequate candidate is not separated from the best
//     by Vuong's test on the held-out residuals), "no significant deficiency" or "unexplained
//     residual".
//  6. extension: the config with the cause (extended.yaml), rerun, and the gain per quantity.
#include <atomic>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "armorflow/analysis/Comparison.hpp"
#include "armorflow/analysis/DiagnosisFit.hpp"
#include "armorflow/analysis/MeasuredData.hpp"
#include "armorflow/analysis/ModelExtensions.hpp"
#include "armorflow/analysis/ModelRunner.hpp"
#include "armorflow/common/Config.hpp"

namespace armorflow::analysis {

struct DiagnosisOptions {
  std::string caseName;              // "" = the only case of the data
  std::vector<Quantity> fit;         // empty: every quantity with a stated (or default) sigma
  std::vector<std::string> only;     // candidates or families to try (empty: all)
  std::vector<std::string> exclude;  // candidates or families not to try
  double alpha = 0.01;               // significance level (Bonferroni over the candidates tested)
  double ambiguity = 2.0;            // held-out chi2 difference below which two causes tie
                                     // (also when Vuong's test does not separate them at alpha)
  int folds = 10;                    // at most this many cross-validation folds
  int timeBlocks = 4;                // groups per particle series (contiguous in time)
  int maxFits = 3;                   // parameter candidates fitted at most
  int maxRunsPerFit = 5;             // new runs per fit at most
  double screenFraction = 0.25;      // fit when the predicted gain >= this x the threshold
  int jobs = 1;                      // model runs at the same time
  std::string outDir;                // DIR: extended.yaml, extended/, report.json, ...
  std::string cacheDir;              // run cache ("" = DIR/runs)
  std::string buildIdentity;         // part of the cache key (RunCache.hpp)
  std::string measuredPath, configPath;  // for messages and the report
};

// What was learned about one candidate.
struct CandidateResult {
  Candidate candidate;
  std::string state;         // "not applicable", "excluded", "insensitive", "screened", "fitted",
                             // "evaluated" (switch or instrument), "failed"
  std::string note;          // why (not applicable, failed run, below the fit threshold ...)
  int runs = 0;              // runs it needed (new or from the cache)
  double sensitivity = 0;    // largest |change| / sigma of a record over the bounds (screening)
  double predictedGain = 0;  // chi2_0 - chi2 predicted by the screening
  bool scored = false;       // has the scores below
  double value = 0;          // fitted parameter (no parameter: 0)
  double sigma = 0;          // its uncertainty: the larger of the curvature of chi2 (times
                             // sqrt(chi2 / (n - k)) when that is above 1) and cvSpread
  double cvSpread = 0;       // jackknife spread of the fold fits
  bool atBound = false;
  double chi2 = 0;                // at the fitted value, all records
  double deltaChi2 = 0;           // chi2_0 - chi2
  double lrPValue = 1;            // P(chi2_k > deltaChi2)
  double aic = 0, bic = 0;        // chi2 + 2k, chi2 + k ln n
  double heldOutChi2 = 0;         // cross-validated
  double fitPValue = 0;           // P(chi2_{n-k} > chi2): adequacy of the extended model
  bool significant = false;       // deltaChi2 above the threshold and held-out chi2 below chi2_0
  std::vector<double> predicted;  // every record at the fitted value
  std::vector<double> heldOut;    // every record predicted without its fold
  std::vector<double> foldValues;
  std::vector<std::pair<double, double>> evaluated;  // (parameter, chi2) of its runs
};

struct ResidualPattern {
  std::vector<std::string> lines;  // for people: biases, trends, worst records
};

struct DiagnosisResult {
  std::string caseName;
  std::vector<Quantity> fit;
  std::vector<Residual> records;     // the baseline's residuals: they define the records
  std::vector<std::string> groupOf;  // cross-validation group of each record
  RecordSet set;                     // measured, sigma, fold of each record
  std::vector<double> baseline;      // simulated values of the baseline
  double zBed = 0;                   // m, the bed level for "height above the bed" (grid bottom)
  std::size_t skippedSamples = 0;    // measured particle samples outside the baseline's time span
  double chi2Base = 0, pBase = 1;
  std::vector<Metrics> baseMetrics;
  std::vector<CandidateResult> candidates;  // ranked: scored by held-out chi2, then the rest
  int tested = 0;                           // M of the Bonferroni correction
  double threshold1 = 0;                    // deltaChi2 needed for one degree of freedom
  std::string status;  // "cause", "ambiguous", "no significant deficiency", "unexplained residual"
  int chosen = -1;     // index into candidates (cause or ambiguous)
  std::vector<int> tied;      // ambiguous: the candidates that explain the data as well
  std::vector<double> vuong;  // Vuong's statistic of the chosen against each tied one
  std::string verdict;        // one paragraph for people
  ResidualPattern basePattern, extendedPattern;
  // The extension (when a cause was found).
  std::string extendedConfig;  // DIR/extended.yaml
  std::string extendedRunDir;
  bool extendedOk = false;
  std::string extendedFailure;
  std::vector<double> extended;  // every record in the rerun
  std::vector<Metrics> heldOutMetrics, extendedMetrics;
  int runsMade = 0, runsReused = 0;
  double wallSeconds = 0;
  bool interrupted = false;
};

// Defaults of DiagnosisOptions::fit for these data: mean_speed (else mean_velocity) and
// displaced_count as the calibration, plus height_difference, particle_position and
// particle_velocity when the data state their uncertainties.
std::vector<Quantity> defaultDiagnosisQuantities(const MeasuredData& caseData);

// Checks before any run (the case, the quantities, probes and steps against the config, the
// options, the candidate names of only/exclude). Fills caseName and fit.
void prepareDiagnosis(const config::Document& base, const MeasuredData& measured,
                      DiagnosisOptions& options);

// Runs the diagnosis. `log` (may be null) gets a line per run and per decision. A failed
// baseline run throws Error(ChildFailed). `stop` ends it after the current runs.
DiagnosisResult diagnose(const config::Document& base, const MeasuredData& measured,
                         const DiagnosisOptions& options, ModelRunner& runner, std::ostream* log,
                         const std::atomic<bool>* stop = nullptr);

// DIR/residuals.csv (every record: baseline, held-out, extended), DIR/report.json and
// DIR/report.md (which shows DIR/plots/*.png when they exist).
void writeResidualsCsv(const DiagnosisResult& r, const std::string& path);
void writeDiagnosisJson(const DiagnosisResult& r, const DiagnosisOptions& o,
                        const std::string& path);
void writeDiagnosisMarkdown(const DiagnosisResult& r, const DiagnosisOptions& o,
                            const std::string& path);

// Writes the plotting script (scripts/diagnose_plots.py, built in) to DIR/plot_diagnosis.py and
// runs it with `python` on DIR/residuals.csv: PNGs in DIR/plots/. Returns "" or why it failed.
std::string makeDiagnosisPlots(const std::string& dir,
                               const std::string& python = "/usr/bin/python3");

}  // namespace armorflow::analysis
