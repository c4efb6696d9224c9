// `armorflow measured`: the measured-data file (docs/measured-data.md).
//   measured import CSV... --out FILE.h5 [--source TEXT]
//   measured check FILE.h5
//   measured extract RUN_DIR --out FILE.h5 [--like MEASURED.h5] [--case NAME] [--grid M]
//                    [--thresholds LIST] [--particles]
//   measured compare MEASURED.h5 SIMULATED.h5|RUN_DIR [--case NAME] [--residuals FILE.csv]
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "Subcommands.hpp"
#include "armorflow/analysis/Comparison.hpp"
#include "armorflow/analysis/CsvImport.hpp"
#include "armorflow/analysis/MeasuredFile.hpp"
#include "armorflow/analysis/SimulatedRecords.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::app {
namespace {
namespace fs = std::filesystem;
using namespace armorflow::analysis;

struct MeasuredArgs {
  std::vector<std::string> csv;
  std::string out, source, file, runDir, like, caseName, measured, simulated, residuals;
  double grid = 0.005;
  std::vector<double> thresholds{0.25, 0.5, 1.0};
  bool particles = false;
};

std::string summary(const MeasuredData& d) {
  std::ostringstream o;
  std::string cases;
  for (const auto& c : d.cases()) cases += (cases.empty() ? "" : ", ") + c;
  o << d.probes.size() << " probe-velocity records, " << d.heightDifferences.size()
    << " height-difference grids, " << d.counts.size() << " displaced-count records, "
    << d.particles.size() << " particle series; cases: " << (cases.empty() ? "none" : cases);
  return o.str();
}

}  // namespace

Subcommand addMeasuredCommand(CLI::App& app) {
  auto a = std::make_shared<MeasuredArgs>();
  auto* m = app.add_subcommand("measured", "measured data: import CSV, check, extract a run's "
                                           "counterpart, compare (docs/measured-data.md)");
  m->require_subcommand(1);
  auto* imp = m->add_subcommand("import", "CSV files (one per record kind) -> measured-data HDF5");
  imp->add_option("csv", a->csv, "CSV files with a header 'name [unit],...'")->required()->check(CLI::ExistingFile);
  imp->add_option("--out", a->out, "the measured-data file to write (.h5)")->required();
  imp->add_option("--source", a->source, "where the data come from (stored in the file)");
  auto* chk = m->add_subcommand("check", "read and check a measured-data file; print a summary");
  chk->add_option("file", a->file, "measured-data file (.h5)")->required();
  auto* ext = m->add_subcommand("extract", "a run's simulated records in the measured-data format");
  ext->add_option("run_dir", a->runDir, "run directory (with results.h5)")->required();
  ext->add_option("--out", a->out, "the file to write (.h5)")->required();
  ext->add_option("--like", a->like, "extract what this measured file holds (its thresholds, grid, particles)");
  ext->add_option("--case", a->caseName, "case name of the records (default: the run name, or the case of --like)");
  ext->add_option("--grid", a->grid, "height-difference grid spacing in m (0: none)")->capture_default_str();
  ext->add_option("--thresholds", a->thresholds, "displacement thresholds in Dn50")->delimiter(',')->capture_default_str();
  ext->add_flag("--particles", a->particles, "also every stone's time series");
  auto* cmp = m->add_subcommand("compare", "residuals, bias, RMSE (also in units of the uncertainty), chi-square");
  cmp->add_option("measured", a->measured, "measured-data file (.h5)")->required();
  cmp->add_option("simulated", a->simulated, "simulated records (.h5, e.g. from 'measured extract') or a run directory")->required();
  cmp->add_option("--case", a->caseName, "the measured case a run directory is compared with");
  cmp->add_option("--residuals", a->residuals, "write every residual to this CSV file");

  auto run = [a, imp, chk, ext, cmp]() -> int {
    if (imp->parsed()) {
      MeasuredData d = importCsv(a->csv);
      if (!a->source.empty()) d.source = a->source;
      if (d.source.empty()) d.source = "CSV import";
      writeMeasured(d, a->out);
      std::cout << a->out << ": " << summary(d) << "\n";
      return 0;
    }
    if (chk->parsed()) {
      const MeasuredData d = readMeasured(a->file);
      std::cout << a->file << ": valid " << kMeasuredFormat << " version " << kMeasuredVersion
                << "; " << summary(d) << "\nsource: " << d.source << "\n";
      return 0;
    }
    if (ext->parsed()) {
      ExtractOptions o;
      if (!a->like.empty()) {
        const MeasuredData like = readMeasured(a->like);
        std::string c = a->caseName;
        if (c.empty()) {
          const auto cases = like.cases();
          if (cases.size() != 1)
            throw Error(ExitCode::Usage, a->like + " holds " + std::to_string(cases.size()) + " cases: choose one with --case");
          c = cases.front();
        }
        o = optionsLike(like, c);
      } else {
        o.caseName = a->caseName.empty() ? fs::path(a->runDir).filename().string() : a->caseName;
        o.gridSpacing = a->grid;
        o.thresholds = a->thresholds;
        o.allParticles = a->particles;
      }
      const MeasuredData d = extractSimulated(a->runDir, o);
      writeMeasured(d, a->out);
      std::cout << a->out << ": " << summary(d) << "\n";
      return 0;
    }
    // compare
    MeasuredData meas = readMeasured(a->measured);
    MeasuredData sim;
    if (fs::is_directory(a->simulated)) {
      std::string c = a->caseName;
      if (c.empty()) {
        const auto cases = meas.cases();
        if (cases.size() != 1)
          throw Error(ExitCode::Usage, a->measured + " holds " + std::to_string(cases.size()) +
                                           " cases: choose the one the run simulates with --case");
        c = cases.front();
      }
      meas = meas.only(c);
      sim = extractSimulated(a->simulated, optionsLike(meas, c));
    } else {
      sim = readMeasured(a->simulated);
      if (!a->caseName.empty()) {
        meas = meas.only(a->caseName);
        sim = sim.only(a->caseName);
      }
    }
    const Comparison c = compare(meas, sim);
    std::cout << "measured " << a->measured << " vs simulated " << a->simulated << " (residual = simulated - measured)\n"
              << metricsTable(c);
    if (!a->residuals.empty()) {
      std::ofstream out(a->residuals);
      out << "quantity,record,unit,measured,simulated,residual,uncertainty\n";
      out.precision(12);
      for (const auto& r : c.residuals) {
        out << quantityName(r.quantity) << ",\"" << r.record << "\"," << quantityUnit(r.quantity) << ","
            << r.measured << "," << r.simulated << "," << r.residual << ",";
        if (r.uncertainty) out << *r.uncertainty;
        out << "\n";
      }
      if (!out) throw ioError("cannot write " + a->residuals);
      std::cout << c.residuals.size() << " residuals -> " << a->residuals << "\n";
    }
    return 0;
  };
  return {m, run};
}

}  // namespace armorflow::app
