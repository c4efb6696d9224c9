// `armorflow diagnose CONFIG --measured FILE --out DIR` (docs/diagnosis.md): runs the model on
// the measured case, shows what it gets wrong (residuals per record, metrics, plots), tries the
// candidate model extensions of the catalogue, reports the cause with its evidence, writes and
// reruns the extended config. `armorflow diagnose --list` prints the catalogue.
#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "Subcommands.hpp"
#include "armorflow/analysis/Diagnosis.hpp"
#include "armorflow/analysis/MeasuredFile.hpp"
#include "armorflow/analysis/ModelExtensions.hpp"
#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/analysis/RunCache.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::app {
namespace {
namespace fs = std::filesystem;
using namespace armorflow::analysis;

std::atomic<bool> g_diagnoseStop{false};
extern "C" void onDiagnoseSignal(int) { g_diagnoseStop = true; }

struct DiagnoseArgs {
  std::string config, measured, out, caseName, cache, python = "/usr/bin/python3";
  std::vector<std::string> fit, only, exclude, sets;
  DiagnosisOptions o;
  bool list = false, noPlots = false;
};

}  // namespace

Subcommand addDiagnoseCommand(CLI::App& app) {
  auto a = std::make_shared<DiagnoseArgs>();
  auto* c = app.add_subcommand("diagnose",
                               "what the model gets wrong against measured data, and which "
                               "candidate model extension explains it (docs/diagnosis.md)");
  c->add_option("config", a->config, "configuration file (YAML)");
  c->add_option("--measured", a->measured, "measured-data file (.h5)");
  c->add_option("--out", a->out,
                "diagnosis directory: report.json, report.md, residuals.csv, plots/, "
                "extended.yaml, extended/, runs/");
  c->add_flag("--list", a->list,
              "print the catalogue of candidate extensions for CONFIG (or all) and exit");
  c->add_option("--case", a->caseName, "measured case (default: the only one)");
  c->add_option("--fit", a->fit,
                "quantities: mean_speed, mean_velocity, displaced_count, height_difference, "
                "particle_position, particle_velocity (default: all with an uncertainty)")
      ->delimiter(',');
  c->add_option("--candidates", a->only, "only these candidates or families (comma-separated)")
      ->delimiter(',');
  c->add_option("--exclude", a->exclude, "not these candidates or families")->delimiter(',');
  c->add_option("--alpha", a->o.alpha, "significance level (Bonferroni over the candidates)")
      ->capture_default_str();
  c->add_option("--ambiguity", a->o.ambiguity,
                "held-out chi2 difference below which two causes tie")
      ->capture_default_str();
  c->add_option("--folds", a->o.folds,
                "cross-validation folds at most (leave one group out when fewer groups)")
      ->capture_default_str();
  c->add_option("--time-blocks", a->o.timeBlocks, "cross-validation groups per particle series")
      ->capture_default_str();
  c->add_option("--max-fits", a->o.maxFits, "parameter candidates fitted at most")
      ->capture_default_str();
  c->add_option("--max-runs-per-fit", a->o.maxRunsPerFit, "new model runs per fit at most")
      ->capture_default_str();
  c->add_option("--jobs", a->o.jobs, "model runs at the same time")->capture_default_str();
  c->add_option("--cache", a->cache, "run cache shared between diagnoses (default DIR/runs)");
  c->add_flag("--no-plots", a->noPlots, "no PNG plots");
  c->add_option("--python", a->python, "python with matplotlib for the plots")
      ->capture_default_str();
  c->add_option("--set", a->sets, "override a key of CONFIG (repeatable)");

  auto run = [a]() -> int {
    if (a->list) {
      if (a->config.empty()) {
        std::cout << catalogueMarkdown();
        return 0;
      }
      const auto base = config::Document::load(a->config, a->sets);
      std::ostringstream s;
      for (const auto& k : candidatesFor(base)) {
        s << k.name << "  [" << k.family << "]  " << k.summary << "\n    sets: ";
        for (std::size_t i = 0; i < k.keys.size(); ++i) s << (i ? ", " : "") << k.keys[i];
        if (k.keys.empty()) s << "(no config key: no run)";
        if (k.parameter)
          s << "\n    parameter: " << k.parameter->key << " in [" << k.parameter->lower << ", "
            << k.parameter->upper << "] " << k.parameter->unit
            << (k.parameter->neutral ? " (baseline at " + exactText(*k.parameter->neutral) + ")"
                                     : std::string());
        if (!k.notApplicable.empty()) s << "\n    not applicable: " << k.notApplicable;
        s << "\n";
      }
      std::cout << s.str();
      return 0;
    }
    if (a->config.empty() || a->measured.empty() || a->out.empty())
      throw Error(ExitCode::Usage,
                  "diagnose: CONFIG, --measured FILE and --out DIR are required (or --list)");
    const auto base = config::Document::load(a->config, a->sets);
    const MeasuredData measured = readMeasured(a->measured);
    DiagnosisOptions& o = a->o;
    o.caseName = a->caseName;
    for (const auto& q : a->fit) {
      const auto v = quantityFromName(q);
      if (!v)
        throw Error(ExitCode::Usage,
                    "--fit: unknown quantity '" + q + "' (expected " + quantityNames() + ")");
      o.fit.push_back(*v);
    }
    o.only = a->only;
    o.exclude = a->exclude;
    o.outDir = a->out;
    o.cacheDir = a->cache;
    o.measuredPath = a->measured;
    o.configPath = a->config;
    const std::string exe = selfExecutable();
    o.buildIdentity = buildIdentity(exe);
    prepareDiagnosis(base, measured, o);  // everything checked before the first run
    std::error_code ec;
    fs::create_directories(a->out, ec);
    if (ec) throw ioError("cannot create " + a->out + ": " + ec.message());

    std::signal(SIGINT, onDiagnoseSignal);
    std::signal(SIGTERM, onDiagnoseSignal);
    std::signal(SIGPIPE, SIG_IGN);
    ProcessRunner runner(exe, &g_diagnoseStop);
    std::cout << "diagnosing " << a->config << " against case '" << o.caseName << "' of "
              << a->measured << " into " << a->out << "/\n";
    const DiagnosisResult r = diagnose(base, measured, o, runner, &std::cout, &g_diagnoseStop);
    const fs::path dir(a->out);
    writeResidualsCsv(r, (dir / "residuals.csv").string());
    std::string plots = "not made (--no-plots)";
    if (!a->noPlots) {
      const std::string why = makeDiagnosisPlots(a->out, a->python);
      plots = why.empty() ? (dir / "plots").string() + "/" : "not made: " + why;
      if (!why.empty()) std::cerr << "armorflow: warning: plots " << plots << "\n";
    }
    writeDiagnosisJson(r, o, (dir / "report.json").string());
    writeDiagnosisMarkdown(r, o, (dir / "report.md").string());
    std::ostringstream s;
    s << "\n" << r.status << ": " << r.verdict << "\n";
    s << "report: " << (dir / "report.md").string() << ", " << (dir / "report.json").string()
      << "; plots: " << plots << "\n"
      << r.runsMade << " runs made, " << r.runsReused << " reused, " << r.wallSeconds << " s\n";
    std::cout << s.str();
    return r.interrupted ? static_cast<int>(ExitCode::Interrupted) : 0;
  };
  return {c, run};
}

}  // namespace armorflow::app
