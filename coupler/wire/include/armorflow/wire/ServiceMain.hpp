#pragma once
// The whole main() of a solver service: command line (--listen ENDPOINT, --idle-timeout S,
// --curve-secret FILE --authorized-keys FILE | --allow-plain-remote: docs/security.md), signal
// handling, endpoint check, and the protocol loop around `handler`.
#include <string>

#include "armorflow/wire/ServiceLoop.hpp"

namespace armorflow::wire {
int serviceMain(int argc, char** argv, Role role, const std::string& name,
                SolverHandler& handler);
}  // namespace armorflow::wire
