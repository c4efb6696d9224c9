// dem_service: the DEM solver as a protocol service. Usage: dem_service --listen ENDPOINT
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>

#include "DemService.hpp"
#include "armorflow/common/Endpoint.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Memory.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  armorflow::keepFreedMemoryForReuse();
  CLI::App app{"ArmorFlow DEM service"};
  armorflow::wire::ServiceOptions opt;
  double idle = 30.0;
  app.add_option("--listen", opt.endpoint, "endpoint to bind: tcp://HOST:PORT or ipc://PATH")->required();
  app.add_option("--idle-timeout", idle, "s: exit when the coupler sends nothing for this long");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  opt.role = armorflow::wire::Role::Dem;
  opt.name = "dem_service";
  opt.idleTimeout = std::chrono::milliseconds(static_cast<long>(idle * 1000));
  opt.stop = &g_stop;
  try {
    armorflow::checkEndpoint(opt.endpoint, "--listen");
    armorflow::dem_service::DemService service;
    return armorflow::wire::runService(opt, service);
  } catch (const armorflow::Error& e) {
    std::cerr << "dem_service: error: " << e.what() << "\n";
    return static_cast<int>(e.code());
  }
}
