#include "armorflow/wire/ServiceMain.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>

#include "armorflow/common/CurveKeyFile.hpp"
#include "armorflow/common/Endpoint.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Memory.hpp"
#include "armorflow/wire/LogLevelOption.hpp"

namespace armorflow::wire {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

// The service's CURVE server settings from its key files; errors name the option.
void configureCurve(ServiceOptions& opt, const std::string& secretFile,
                    const std::string& keysFile) {
  if (secretFile.empty() || keysFile.empty())
    throw Error(ExitCode::Usage,
                secretFile.empty()
                    ? "--authorized-keys needs --curve-secret (this service's secret key file)"
                    : "--curve-secret needs --authorized-keys (the public keys to admit)");
  auto named = [](const char* option, auto&& read) {
    try {
      return read();
    } catch (const Error& e) {
      throw Error(e.code(), std::string(option) + ": " + e.what());
    }
  };
  requireCurve(opt.name);
  opt.curve.enabled = true;
  opt.curve.server = true;
  opt.curve.secretKey =
      named("--curve-secret", [&] { return readCurveKeyFile(secretFile, KeyKind::Secret); });
  opt.curve.publicKey = curvePublicKey(opt.curve.secretKey);
  opt.authorisedKeys = named("--authorized-keys", [&] { return readAuthorisedKeys(keysFile); });
  opt.authorisedKeysFile = keysFile;
}
}  // namespace

int serviceMain(int argc, char** argv, Role role, const std::string& name, SolverHandler& handler) {
  keepFreedMemoryForReuse();
  CLI::App app{"ArmorFlow " + name + ": a solver service speaking the coupling protocol"};
  ServiceOptions opt;
  double idle = 30.0;
  app.add_option("--listen", opt.endpoint, "endpoint to bind: tcp://HOST:PORT or ipc://PATH")
      ->required();
  app.add_option("--idle-timeout", idle, "s: exit when the coupler sends nothing for this long");
  app.add_option("--max-message-bytes", opt.maxMessageBytes,
                 "largest frame accepted (ZMQ_MAXMSGSIZE), bytes; a coupler that launches the "
                 "service sets it through the environment")
      ->envname("ARMORFLOW_MAX_MESSAGE_BYTES")
      ->check(CLI::Range(std::int64_t{1024}, std::int64_t{1} << 40));
  std::string curveSecret, authorizedKeys;
  app.add_option("--curve-secret", curveSecret,
                 "CURVE: this service's secret key file (armorflow keygen); with it the service "
                 "admits only the coupler keys of --authorized-keys (docs/security.md)")
      ->envname("ARMORFLOW_CURVE_SECRET");
  app.add_option("--authorized-keys", authorizedKeys,
                 "CURVE: file of the public keys admitted, one per line")
      ->envname("ARMORFLOW_AUTHORIZED_KEYS");
  app.add_flag("--allow-plain-remote", opt.allowPlainRemote,
               "listen without CURVE on a non-loopback endpoint (anyone who can reach it may "
               "connect)")
      ->envname("ARMORFLOW_ALLOW_PLAIN_REMOTE");
  std::string level = "info";
  addLogLevelOption(app, level, "of this service (a coupler that launches it passes its own)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : static_cast<int>(ExitCode::Usage);
  }
  Logger::setLevel(logLevelNames().at(level));
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  opt.role = role;
  opt.name = name;
  opt.idleTimeout = std::chrono::milliseconds(static_cast<long>(idle * 1000));
  opt.stop = &g_stop;
  try {
    checkEndpoint(opt.endpoint, "--listen");
    if (!curveSecret.empty() || !authorizedKeys.empty())
      configureCurve(opt, curveSecret, authorizedKeys);
    return runService(opt, handler);
  } catch (const Error& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return static_cast<int>(e.code());
  }
}

}  // namespace armorflow::wire
