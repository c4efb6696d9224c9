// `armorflow calibrate CONFIG --measured FILE --key KEY=LO:HI ... [--max-runs N] --out DIR`
// (docs/calibration.md): fits config keys to measured records, one full coupled run per
// evaluation in DIR/runs/NNN/, the result in DIR/calibration.json and a table on stdout.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "Subcommands.hpp"
#include "armorflow/analysis/Calibration.hpp"
#include "armorflow/analysis/MeasuredFile.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::app {
namespace {
namespace fs = std::filesystem;
using namespace armorflow::analysis;

std::atomic<bool> g_calibrationStop{false};
extern "C" void onCalibrationSignal(int) { g_calibrationStop = true; }

struct CalibrateArgs {
  std::string config, measured, out, caseName, algorithm = "bobyqa";
  std::vector<std::string> keys, sets, fit;
  int maxRuns = 30;
  double xtol = 1e-3, ftol = 1e-4, step = 0.1;
};

}  // namespace

std::string selfExecutable() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("armorflow") : p.string();
}

Subcommand addCalibrateCommand(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  auto* c = app.add_subcommand("calibrate", "fit config keys to measured data, one coupled run per "
                                            "evaluation (docs/calibration.md)");
  c->add_option("config", a->config, "configuration file (YAML)")->required();
  c->add_option("--measured", a->measured, "measured-data file (.h5)")->required();
  c->add_option("--key", a->keys, "a key to fit with its bounds: --key dem.contact.stone.mu=0.3:0.9 (repeatable; "
                                  "list items as flow.steps[1].velocity)")->required();
  c->add_option("--out", a->out, "calibration directory: runs/NNN/, calibration.json")->required();
  c->add_option("--max-runs", a->maxRuns, "model runs at most")->capture_default_str();
  c->add_option("--case", a->caseName, "measured case to fit (default: the only one)");
  c->add_option("--fit", a->fit, "quantities to fit: mean_speed, mean_velocity, displaced_count, "
                                 "height_difference, particle_position, particle_velocity (default: "
                                 "mean_speed or mean_velocity, and displaced_count, as measured)")->delimiter(',');
  c->add_option("--algorithm", a->algorithm, "NLopt derivative-free optimiser: bobyqa, neldermead, sbplx, cobyla")
      ->capture_default_str();
  c->add_option("--xtol", a->xtol, "stop when a step moves every key by less than this fraction of its range")
      ->capture_default_str();
  c->add_option("--ftol", a->ftol, "stop when chi-square changes by less than this")->capture_default_str();
  c->add_option("--initial-step", a->step, "first step as a fraction of each key's range")->capture_default_str();
  c->add_option("--set", a->sets, "override a key of CONFIG for every run (repeatable)");

  auto run = [a]() -> int {
    const auto base = config::Document::load(a->config, a->sets);
    const MeasuredData measured = readMeasured(a->measured);
    CalibrationOptions o;
    for (const auto& k : a->keys) o.parameters.push_back(parseParameter(k));
    o.caseName = a->caseName;
    for (const auto& q : a->fit) {
      const auto v = quantityFromName(q);
      if (!v) throw Error(ExitCode::Usage, "--fit: unknown quantity '" + q + "' (expected " + quantityNames() + ")");
      o.fit.push_back(*v);
    }
    o.algorithm = a->algorithm;
    o.maxRuns = a->maxRuns;
    o.xtol = a->xtol;
    o.ftol = a->ftol;
    o.initialStep = a->step;
    o.outDir = a->out;
    o.measuredPath = a->measured;
    prepareCalibration(base, measured, o);  // everything checked before the first run

    std::signal(SIGINT, onCalibrationSignal);
    std::signal(SIGTERM, onCalibrationSignal);
    std::signal(SIGPIPE, SIG_IGN);
    ProcessRunner runner(selfExecutable(), &g_calibrationStop);
    std::cout << "calibrating " << o.parameters.size() << " key(s) of " << a->config << " to case '"
              << o.caseName << "' of " << a->measured << " with " << o.algorithm << ", at most "
              << o.maxRuns << " runs into " << a->out << "/runs/\n";
    const CalibrationResult r = calibrate(base, measured, o, runner, &std::cout, &g_calibrationStop);
    const std::string json = (fs::path(a->out) / "calibration.json").string();
    writeCalibrationJson(r, o, json);
    std::ostringstream s;
    s << "\nfitted (" << r.runs.size() << " runs, " << r.stopReason << "; best run "
      << r.fitted().index << "):\n";
    for (std::size_t i = 0; i < o.parameters.size(); ++i) {
      const auto& p = o.parameters[i];
      s << "  " << p.key << " = " << exactText(r.fitted().values[i]) << (p.unit.empty() ? "" : " ")
        << p.unit << "   (start " << p.start << ", bounds [" << p.lower << ", " << p.upper << "])\n";
    }
    const double n = static_cast<double>(std::max<std::size_t>(r.records, 1));
    s << "misfit chi2: before " << r.start().misfit << " (chi2/n " << r.start().misfit / n << "), after "
      << r.fitted().misfit << " (chi2/n " << r.fitted().misfit / n << "), n = " << r.records << " records\n";
    for (const auto& m : r.fitted().metrics)
      s << "  " << quantityName(m.quantity) << ": bias " << m.bias << " " << quantityUnit(m.quantity)
        << ", RMSE " << m.rmse << " " << quantityUnit(m.quantity) << " (" << m.rmseSigma.value_or(0)
        << " sigma)\n";
    s << "result: " << json << "\n";
    std::cout << s.str();
    return r.interrupted ? static_cast<int>(ExitCode::Interrupted) : 0;
  };
  return {c, run};
}

}  // namespace armorflow::app
