// `armorflow synth CONFIG --effect KEY --magnitude X --seed N --out FILE`: runs the model with
// KEY = X (or with a candidate extension of the diagnosis catalogue) and writes its records as
// measured data with the flume's ADV noise (docs/calibration.md "Synthetic data"), for tests
// and demos of calibration and diagnosis.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "Subcommands.hpp"
#include "armorflow/analysis/MeasuredFile.hpp"
#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/analysis/Synthesis.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::app {
namespace {
using namespace armorflow::analysis;

struct SynthArgs {
  std::string config, effect, out, runDir, caseName;
  std::optional<double> magnitude;
  double noiseScale = 1.0, grid = 0.005, positionNoise = 0, velocityNoise = 0, heightNoise = 0;
  std::vector<double> scanRegion;  // x0, y0, x1, y1 (m)
  std::uint64_t seed = 1;
  std::vector<double> thresholds{0.25, 0.5, 1.0};
  std::vector<std::string> sets;
  bool particles = false;
};

}  // namespace

Subcommand addSynthCommand(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  auto* c = app.add_subcommand("synth", "run the model with KEY = X and write its records as measured "
                                        "data with ADV noise (docs/calibration.md)");
  c->add_option("config", a->config, "configuration file (YAML)")->required();
  c->add_option("--effect", a->effect, "the config key to set (any number key; list items as flow.steps[1].velocity), "
                                      "or a candidate of the diagnosis catalogue (armorflow diagnose --list CONFIG)")
      ->required();
  c->add_option("--magnitude", a->magnitude, "the key's value or the candidate's parameter (none for a switch)");
  c->add_option("--seed", a->seed, "seed of the measurement noise")->required();
  c->add_option("--out", a->out, "measured-data file to write (.h5)")->required();
  c->add_option("--run-dir", a->runDir, "where the model runs (default: FILE without .h5 + '-run')");
  c->add_option("--noise-scale", a->noiseScale, "factor on the noise (0: none; the uncertainty is still stated)")
      ->capture_default_str();
  c->add_option("--case", a->caseName, "case name of the records (default: run.name)");
  c->add_option("--grid", a->grid, "height-difference grid spacing in m (0: none)")->capture_default_str();
  c->add_option("--thresholds", a->thresholds, "displacement thresholds in Dn50")->delimiter(',')->capture_default_str();
  c->add_flag("--particles", a->particles, "also every stone's time series");
  c->add_option("--position-noise", a->positionNoise, "sigma in m of the noise on particle positions (0: none)")
      ->capture_default_str();
  c->add_option("--velocity-noise", a->velocityNoise, "sigma in m/s of the noise on particle velocities (0: none)")
      ->capture_default_str();
  c->add_option("--height-noise", a->heightNoise, "sigma in m of the noise on height differences (0: none)")
      ->capture_default_str();
  c->add_option("--scan-region", a->scanRegion,
                "X0,Y0,X1,Y1 in m: the scanned area of the bed; every point of the --grid lattice in it has "
                "data (no stone = the floor) instead of only the points under stones")
      ->delimiter(',')
      ->expected(4);
  c->add_option("--set", a->sets, "override a key of CONFIG (repeatable)");

  auto run = [a]() -> int {
    const auto base = config::Document::load(a->config, a->sets);
    SynthOptions o;
    o.effectKey = a->effect;
    o.magnitude = a->magnitude;
    o.seed = a->seed;
    o.noiseScale = a->noiseScale;
    o.positionNoise = a->positionNoise;
    o.velocityNoise = a->velocityNoise;
    o.heightNoise = a->heightNoise;
    std::filesystem::path out(a->out);
    o.runDir = a->runDir.empty() ? (out.parent_path() / (out.stem().string() + "-run")).string() : a->runDir;
    o.caseName = a->caseName;
    o.extract.gridSpacing = a->grid;
    o.extract.thresholds = a->thresholds;
    o.extract.allParticles = a->particles;
    if (!a->scanRegion.empty()) {
      const auto& r = a->scanRegion;
      if (!(a->grid > 0) || !(r[2] > r[0]) || !(r[3] > r[1]))
        throw Error(ExitCode::Usage, "synth: --scan-region X0,Y0,X1,Y1 needs X1 > X0, Y1 > Y0 and --grid > 0");
      o.extract.region = scanRegion(r[0], r[1], r[2], r[3], a->grid);
    }
    ProcessRunner runner(selfExecutable());
    const MeasuredData d = synthesize(base, o, runner);
    writeMeasured(d, a->out);
    std::cout << a->out << ": synthetic data with " << a->effect << " = "
              << (a->magnitude ? exactText(*a->magnitude) : std::string("on"))
              << " (noise seed " << a->seed << ", scale " << a->noiseScale << "): " << d.probes.size()
              << " probe records, " << d.counts.size() << " count records, " << d.heightDifferences.size()
              << " grids, " << d.particles.size() << " particle series; model run in " << o.runDir << "\n";
    return 0;
  };
  return {c, run};
}

}  // namespace armorflow::app
