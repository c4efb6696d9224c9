#pragma once
// The `security` section and the services' key files (docs/security.md): which service
// connections use ZeroMQ CURVE and with which keys. Read and checked with the rest of the
// configuration, before anything starts: the key files must exist and hold well-formed keys,
// and a plain connection to a non-loopback endpoint needs security.allow_plain_remote.
#include <string>

#include "armorflow/common/Config.hpp"

namespace armorflow::coupling {

struct ServiceSettings;

struct ServiceSecurity {
  bool curve = false;         // this connection uses CURVE
  std::string publicKeyFile;  // the service's public key: the coupler accepts only its holder
  std::string publicKey;      // Z85
  std::string secretKeyFile;  // launched services: handed to the child (ARMORFLOW_CURVE_SECRET)
};

struct SecuritySettings {
  std::string mode = "auto";  // auto | on | off
  bool allowPlainRemote = false;
  std::string keysDir;             // absolute
  std::string couplerSecretFile;   // absolute
  std::string couplerSecretKey;    // Z85
  std::string authorizedKeysFile;  // for launched services; "" = RUN_DIR/authorized_keys
  ServiceSecurity dem, cfd;
  bool anyCurve() const { return dem.curve || cfd.curve; }
};

// Adds security.* and services.{dem,cfd}.{public_key,secret_key}.
void addSecuritySchema(config::Schema& s);
// Decides CURVE per service from security.curve and the endpoints, resolves and reads the key
// files. Throws Error(Config) naming the file:line, the key, the value and what was expected.
SecuritySettings readSecuritySettings(const config::Config& c, const ServiceSettings& dem,
                                      const ServiceSettings& cfd);

}  // namespace armorflow::coupling
