#include "armorflow/coupling/SecuritySettings.hpp"

#include <filesystem>

#include "armorflow/common/CurveKeyFile.hpp"
#include "armorflow/common/Endpoint.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

namespace armorflow::coupling {
namespace fs = std::filesystem;

void addSecuritySchema(config::Schema& s) {
  s.choice("security.curve", std::string("auto"), {"auto", "on", "off"},
           "ZeroMQ CURVE (encryption and mutual authentication) on the service connections: "
           "auto = on every endpoint that is not loopback (tcp://127.x, localhost, [::1] and "
           "ipc:// stay plain); on = on every endpoint; off = none (docs/security.md)");
  s.boolean("security.allow_plain_remote", false,
            "with curve: off, allow plain connections to non-loopback endpoints (anyone on the "
            "network can then read the exchange and drive the services)");
  s.string("security.keys_dir", std::string("keys"),
           "folder of the key files written by `armorflow keygen`, relative to the current "
           "folder; the other key paths are relative to it");
  s.string("security.coupler_key", std::string("coupler.key_secret"),
           "the coupler's secret key file (its public key is derived from it)");
  s.string("security.authorized_keys", std::string(""),
           "authorised-keys file handed to the services the coupler launches with CURVE; '' = "
           "RUN_DIR/authorized_keys holding only the coupler's key");
  for (const char* svc : {"dem", "cfd"}) {
    const std::string name = std::string(svc) + "_service";
    s.string(std::string("services.") + svc + ".public_key", std::string(""),
             "with CURVE: the service's public key file; the coupler connects only to the holder "
             "of its secret; '' = " +
                 name + ".key");
    s.string(std::string("services.") + svc + ".secret_key", std::string(""),
             "with CURVE and launch: true: the service's secret key file, handed to the child "
             "(ARMORFLOW_CURVE_SECRET); '' = " +
                 name + ".key_secret");
  }
}

namespace {

std::string resolve(const std::string& dir, const std::string& file) {
  const fs::path p(file);
  return (p.is_absolute() ? p : fs::path(dir) / p).lexically_normal().string();
}

// Runs `read`, naming the config key (and where it was set) and why CURVE is on in any error.
template <class F>
auto named(const config::Config& c, const std::string& key, const std::string& value,
           const std::string& why, F&& read) {
  try {
    return read();
  } catch (const Error& e) {
    throw configError(c.where(key) + ": key '" + key + "' = '" + value + "': " + e.what() + " [" +
                      why + "]");
  }
}

}  // namespace

SecuritySettings readSecuritySettings(const config::Config& c, const ServiceSettings& dem,
                                      const ServiceSettings& cfd) {
  SecuritySettings s;
  s.mode = c.string("security.curve");
  s.allowPlainRemote = c.boolean("security.allow_plain_remote");
  s.keysDir = fs::absolute(c.string("security.keys_dir")).lexically_normal().string();

  auto decide = [&](const ServiceSettings& svc, const char* key, ServiceSecurity& out) {
    const bool loopback = svc.endpoint == "auto" || isLoopbackEndpoint(svc.endpoint);
    out.curve = s.mode == "on" || (s.mode == "auto" && !loopback);
    if (s.mode == "off" && !loopback && !s.allowPlainRemote)
      throw configError(c.where(std::string("services.") + key + ".endpoint") + ": key 'services." +
                        key + ".endpoint' = '" + svc.endpoint +
                        "' is not a loopback endpoint and security.curve = off: the connection "
                        "would be neither authenticated nor encrypted. Expected security.curve: "
                        "auto or on (docs/security.md), or security.allow_plain_remote: true to "
                        "accept that");
  };
  decide(dem, "dem", s.dem);
  decide(cfd, "cfd", s.cfd);
  if (!s.anyCurve()) return s;
  auto reason = [&](const ServiceSettings& svc) {
    return "CURVE is on for " + svc.name + " at " + svc.endpoint + ": security.curve = " + s.mode +
           (s.mode == "auto" ? " and the endpoint is not loopback" : "");
  };
  const std::string why = reason(s.dem.curve ? dem : cfd);

  const std::string coupler = c.string("security.coupler_key");
  s.couplerSecretFile = resolve(s.keysDir, coupler);
  s.couplerSecretKey = named(c, "security.coupler_key", coupler, why, [&] {
    return readCurveKeyFile(s.couplerSecretFile, KeyKind::Secret);
  });
  const std::string authorized = c.string("security.authorized_keys");
  if (!authorized.empty()) {
    s.authorizedKeysFile = resolve(s.keysDir, authorized);
    named(c, "security.authorized_keys", authorized, why,
          [&] { return readAuthorisedKeys(s.authorizedKeysFile); });
  }
  auto keys = [&](const ServiceSettings& svc, const char* key, ServiceSecurity& out) {
    if (!out.curve) return;
    const std::string prefix = std::string("services.") + key;
    std::string pub = c.string(prefix + ".public_key");
    if (pub.empty()) pub = svc.name + ".key";
    out.publicKeyFile = resolve(s.keysDir, pub);
    out.publicKey = named(c, prefix + ".public_key", pub, reason(svc),
                          [&] { return readCurveKeyFile(out.publicKeyFile, KeyKind::Public); });
    if (!svc.launch) return;
    std::string sec = c.string(prefix + ".secret_key");
    if (sec.empty()) sec = svc.name + ".key_secret";
    out.secretKeyFile = resolve(s.keysDir, sec);
    named(c, prefix + ".secret_key", sec, reason(svc),
          [&] { return readCurveKeyFile(out.secretKeyFile, KeyKind::Secret); });
  };
  keys(dem, "dem", s.dem);
  keys(cfd, "cfd", s.cfd);
  return s;
}

}  // namespace armorflow::coupling
