// armorflow: the coupler command. Subcommands: check (validate only), run (launch or connect to
// the services and run the coupled stages), resume (continue a run from its latest checkpoint).
// Exit codes: README.md "Exit codes".
#include <CLI/CLI.hpp>

#include <unistd.h>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>

#include "Subcommands.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/common/Memory.hpp"
#include "armorflow/coupler/Conductor.hpp"
#include "armorflow/coupling/RunSettings.hpp"
#include "armorflow/wire/Curve.hpp"
#include "armorflow/wire/LogLevelOption.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

std::string executableDir() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : p.parent_path().string();
}

std::string defaultRunDir(const std::string& name) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return "runs/" + name + "-" + stamp;
}
}  // namespace

int main(int argc, char** argv) {
  armorflow::keepFreedMemoryForReuse();
  using armorflow::ExitCode;
  CLI::App app{"ArmorFlow: coupled DEM-CFD simulation of armor-stone revetments"};
  app.require_subcommand(1);
  std::string logLevel = "info";
  armorflow::wire::addLogLevelOption(app, logLevel,
                                     "of the coupler and of the services it launches");
  std::string configPath, outDir;
  std::vector<std::string> sets;

  auto* check = app.add_subcommand("check", "validate a configuration; start nothing");
  check->add_option("config", configPath, "configuration file (YAML)")->required();
  check->add_option("--set", sets, "override a key: --set dem.contact.kn=1e8 (repeatable)");

  auto* run = app.add_subcommand("run", "run the coupled process group");
  run->add_option("config", configPath, "configuration file (YAML)")->required();
  run->add_option("--out", outDir, "run directory (default runs/NAME-DATE-TIME)");
  run->add_option("--set", sets, "override a key: --set dem.contact.kn=1e8 (repeatable)");

  std::string resumeDir;
  auto* resume = app.add_subcommand(
      "resume",
      "continue an interrupted run from its latest complete checkpoint, with its own "
      "config.yaml, appending to its results.h5 (docs/checkpoint.md)");
  resume->add_option("run_dir", resumeDir, "the run directory")
      ->required()
      ->check(CLI::ExistingDirectory);

  auto* schema = app.add_subcommand("schema", "print every configuration key as a Markdown table");

  std::string keyDir, keyName = "coupler";
  auto* keygen = app.add_subcommand(
      "keygen",
      "write a CURVE key pair: DIR/NAME.key (public) and DIR/NAME.key_secret (mode "
      "0600) for authenticated, encrypted connections (docs/security.md)");
  keygen->add_option("--out", keyDir, "folder of the key files (created with mode 0700)")
      ->required();
  keygen->add_option("--name", keyName, "name of the pair: coupler, dem_service, cfd_service, ...")
      ->capture_default_str();
  // measured, calibrate, synth, diagnose: each in its own source file (Subcommands.hpp).
  const armorflow::app::Subcommand more[] = {
      armorflow::app::addMeasuredCommand(app), armorflow::app::addCalibrateCommand(app),
      armorflow::app::addSynthCommand(app), armorflow::app::addDiagnoseCommand(app)};

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : static_cast<int>(ExitCode::Usage);
  }
  armorflow::Logger::setLevel(armorflow::logLevelNames().at(logLevel));
  ::setenv("ARMORFLOW_LOG_LEVEL", logLevel.c_str(), 1);  // the level of the services launched

  try {
    for (const auto& m : more)
      if (m.command->parsed()) return m.run();
    if (schema->parsed()) {
      std::cout << armorflow::coupling::runSchema("armorflow").reference("Configuration keys");
      return 0;
    }
    if (keygen->parsed()) {
      const auto f = armorflow::wire::writeCurveKeyPair(keyDir, keyName);
      std::cout << "public key " << f.publicKey << "\n  " << f.publicFile << "\n  " << f.secretFile
                << " (secret, mode 0600)\nAdmit it on a service: cat " << f.publicFile
                << " >> authorized_keys\n";
      return 0;
    }
    if (resume->parsed()) configPath = (std::filesystem::path(resumeDir) / "config.yaml").string();
    const auto doc = armorflow::config::Document::load(configPath, sets);
    const auto settings = armorflow::coupling::readRunSettings(doc);
    if (check->parsed()) {
      std::cout << configPath << ": valid (" << settings.steps.size() << " flow steps, "
                << settings.grid.cellCount() << " cells, up to " << settings.plannedEndTime()
                << " s simulated)\n";
      return 0;
    }
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::signal(SIGPIPE, SIG_IGN);
    armorflow::coupler::RunOptions opt;
    opt.runDir = resume->parsed() ? resumeDir
                 : outDir.empty() ? defaultRunDir(settings.name)
                                  : outDir;
    opt.resume = resume->parsed();
    opt.executableDir = executableDir();
    opt.stop = &g_stop;
    const auto sum = armorflow::coupler::runCoupled(settings, doc, opt);
    const auto dir = std::filesystem::absolute(opt.runDir).string();
    if (sum.exitCode == 0) {
      std::cout << "\nrun complete: " << sum.couplingSteps << " coupling steps, "
                << sum.simulatedTime << " s simulated in " << sum.wallSeconds << " s wall "
                << "(DEM " << sum.demSeconds << " s, CFD " << sum.cfdSeconds << " s, exchange "
                << sum.exchangeSeconds << " s = "
                << (sum.wallSeconds > 0 ? 100.0 * sum.exchangeSeconds / sum.wallSeconds : 0.0)
                << " %)\nresults: " << dir << "/results.h5 (open " << dir
                << "/results.xmf in ParaView); logs: " << dir << "/logs/\n";
    } else {
      std::cerr << "armorflow: error (exit code " << sum.exitCode << "): " << sum.message
                << "\nwhat was written so far: " << dir << "/results.h5; logs: " << dir
                << "/logs/\n";
    }
    return sum.exitCode;
  } catch (const armorflow::Error& e) {
    std::cerr << "armorflow: error: " << e.what() << "\n";
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::cerr << "armorflow: internal error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::Internal);
  }
}
