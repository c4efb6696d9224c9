#pragma once
// --log-level (environment ARMORFLOW_LOG_LEVEL) of the coupler and of the services: one of
// logLevelNames() (README, "Commands"). Header-only: the callers link CLI11 themselves.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "armorflow/common/Log.hpp"

namespace armorflow::wire {

// Adds the option to `app`, storing the level's name in `level`; `whose` completes the help
// ("of the coupler and of the services it launches").
inline CLI::Option* addLogLevelOption(CLI::App& app, std::string& level, const std::string& whose) {
  std::vector<std::string> names;
  for (const auto& entry : logLevelNames()) names.push_back(entry.first);
  return app
      .add_option("--log-level", level,
                  "debug, info, warning or error, " + whose +
                      " (debug: the CFD's outer iterations of every step)")
      ->envname("ARMORFLOW_LOG_LEVEL")
      ->check(CLI::IsMember(names));
}

}  // namespace armorflow::wire
