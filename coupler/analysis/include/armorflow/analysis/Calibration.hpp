#pragma once
// Calibration: fits numeric config keys to measured records (docs/calibration.md). Each
// evaluation is a full run of the coupled model in its own directory (ModelRunner); the misfit
// is χ² = Σ ((simulated − measured)/σ)² over the fitted quantities (σ: the stated uncertainty,
// else the defaults of CompareOptions::defaultUncertainties). The optimiser is NLopt's
// derivative-free BOBYQA (Powell 2009, bound-constrained quadratic models) or Nelder–Mead /
// Sbplx / COBYLA, on the keys scaled to [0, 1] within their bounds.
#include <atomic>
#include <iosfwd>
#include <string>
#include <vector>

#include "armorflow/analysis/Comparison.hpp"
#include "armorflow/analysis/MeasuredData.hpp"
#include "armorflow/analysis/ModelRunner.hpp"
#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/common/Config.hpp"

namespace armorflow::analysis {

struct CalibrationOptions {
  std::vector<Parameter> parameters;   // checked by prepareCalibration
  std::string caseName;                // "" = the only case of the measured data
  std::vector<Quantity> fit;           // empty = mean_speed (or mean_velocity) and displaced_count, as present
  std::string algorithm = "bobyqa";    // bobyqa, neldermead, sbplx, cobyla
  int maxRuns = 30;                    // evaluations of the model at most
  double xtol = 1e-3;                  // stop when a step changes every key by less (fraction of its range)
  double ftol = 1e-4;                  // ... or χ² by less than this
  double initialStep = 0.1;            // first step, fraction of each range
  std::string outDir;                  // DIR: DIR/runs/NNN/, DIR/calibration.json
  std::string measuredPath;            // for the record in calibration.json
};

struct CalibrationRun {
  int index = 0;
  std::vector<double> values;
  bool ok = false;
  double misfit = 0;                 // χ² (meaningful if ok)
  std::vector<Metrics> metrics;      // of the fitted quantities
  ModelRun run;
  std::string failure;               // why not ok
};

struct CalibrationResult {
  std::vector<CalibrationRun> runs;
  std::size_t best = 0;              // index into runs
  std::string algorithm;             // NLopt's name
  std::string stopReason;
  std::vector<Quantity> fit;
  std::string caseName;
  std::size_t records = 0;           // residuals in χ²
  bool interrupted = false;          // stopped by `stop` (SIGINT / SIGTERM); runs so far are kept
  const CalibrationRun& start() const { return runs.front(); }
  const CalibrationRun& fitted() const { return runs[best]; }
};

// Checks everything that can be checked before any run: keys and bounds against the schema,
// the algorithm name, the case, that the measured data hold records of the fitted quantities,
// that their probes are probes of the config (cfd.probes) and their steps flow steps of it,
// and the config itself at the start values. Fills in options.caseName and options.fit.
void prepareCalibration(const config::Document& base, const MeasuredData& measured,
                        CalibrationOptions& options);

// The measured-data checks of prepareCalibration that do not concern keys (shared with the
// diagnosis): the case (chosen if empty and the data hold only one), the fitted quantities
// (defaulted as documented if empty) with records and uncertainties, probes that are probes of
// the config and steps that are flow steps of it. `measuredPath` names the data in messages.
void checkMeasuredForModel(const config::Document& base, const MeasuredData& measured,
                           const std::string& measuredPath, std::string& caseName,
                           std::vector<Quantity>& fit);

// The measured records that the quantities `fit` use (probes with speeds or components, counts,
// grids, particle series).
MeasuredData recordsFor(const MeasuredData& measured, const std::vector<Quantity>& fit);

// Runs the fit. `table` (may be null) gets one line per run as it finishes. A failed start run
// throws Error(ChildFailed); `stop` ends the fit after the current run (result.interrupted).
CalibrationResult calibrate(const config::Document& base, const MeasuredData& measured,
                            const CalibrationOptions& options, ModelRunner& runner,
                            std::ostream* table, const std::atomic<bool>* stop = nullptr);

// The χ² and metrics of one run directory against the measured data (as in the calibration).
struct Misfit {
  bool ok = false;
  double chi2 = 0;
  std::size_t records = 0;
  std::vector<Metrics> metrics;
  std::string failure;
};
Misfit misfitOf(const std::string& runDir, const MeasuredData& measuredCase,
                const std::string& caseName, const std::vector<Quantity>& fit);

// calibration.json: keys, bounds, algorithm, every run, before and after.
void writeCalibrationJson(const CalibrationResult& r, const CalibrationOptions& o,
                          const std::string& path);

}  // namespace armorflow::analysis
