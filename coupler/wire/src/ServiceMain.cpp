#include "armorflow/wire/ServiceMain.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>

#include "armorflow/common/Endpoint.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Memory.hpp"

namespace armorflow::wire {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }
}  // namespace

int serviceMain(int argc, char** argv, Role role, const std::string& name,
                SolverHandler& handler) {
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : static_cast<int>(ExitCode::Usage);
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  opt.role = role;
  opt.name = name;
  opt.idleTimeout = std::chrono::milliseconds(static_cast<long>(idle * 1000));
  opt.stop = &g_stop;
  try {
    checkEndpoint(opt.endpoint, "--listen");
    return runService(opt, handler);
  } catch (const Error& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return static_cast<int>(e.code());
  }
}

}  // namespace armorflow::wire
