#pragma once
// The coupler's side of CURVE (docs/security.md): from the checked settings, the CURVE client
// options of each service connection, and what a launched CURVE service is given (its secret
// key file and an authorised-keys file, through ARMORFLOW_CURVE_SECRET and
// ARMORFLOW_AUTHORIZED_KEYS, so that no key is on a command line).
#include <string>

#include "armorflow/common/Log.hpp"
#include "armorflow/coupling/RunSettings.hpp"
#include "armorflow/wire/Curve.hpp"
#include "armorflow/wire/Messages.hpp"

namespace armorflow::coupler {

struct CouplerSecurity {
  wire::CurveOptions dem, cfd;                          // the coupler's end of each connection
  std::string demSecretFile, cfdSecretFile;             // launched CURVE services
  std::string authorizedKeysFile;                       // given to launched CURVE services
  bool demPlainRemote = false, cfdPlainRemote = false;  // allowed by security.allow_plain_remote

  const wire::CurveOptions& client(wire::Role role) const {
    return role == wire::Role::Dem ? dem : cfd;
  }
  // Sets (CURVE) or clears (plain) the child's key variables just before it is launched, and
  // ARMORFLOW_ALLOW_PLAIN_REMOTE for a plain child on a non-loopback endpoint.
  void prepareChild(wire::Role role) const;
};

// Checks what needs ZeroMQ itself (CURVE available, the coupler's public key from its secret,
// launched services' key pairs, the coupler's key in security.authorized_keys) and writes
// RUN_DIR/authorized_keys when that key is ''. Throws Error(Config). Call before any launch.
CouplerSecurity prepareSecurity(const coupling::RunSettings& s, const std::string& runDir,
                                const Logger& log);

}  // namespace armorflow::coupler
