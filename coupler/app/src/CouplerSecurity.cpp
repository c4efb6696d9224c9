#include "CouplerSecurity.hpp"

#include <sys/stat.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "armorflow/common/CurveKeyFile.hpp"
#include "armorflow/common/Endpoint.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::coupler {
namespace fs = std::filesystem;

void CouplerSecurity::prepareChild(wire::Role role) const {
  const std::string& secret = role == wire::Role::Dem ? demSecretFile : cfdSecretFile;
  if (client(role).enabled) {
    ::setenv("ARMORFLOW_CURVE_SECRET", secret.c_str(), 1);
    ::setenv("ARMORFLOW_AUTHORIZED_KEYS", authorizedKeysFile.c_str(), 1);
  } else {
    ::unsetenv("ARMORFLOW_CURVE_SECRET");
    ::unsetenv("ARMORFLOW_AUTHORIZED_KEYS");
  }
  if (role == wire::Role::Dem ? demPlainRemote : cfdPlainRemote)
    ::setenv("ARMORFLOW_ALLOW_PLAIN_REMOTE", "true", 1);
  else
    ::unsetenv("ARMORFLOW_ALLOW_PLAIN_REMOTE");
}

CouplerSecurity prepareSecurity(const coupling::RunSettings& s, const std::string& runDir,
                                const Logger& log) {
  const coupling::SecuritySettings& sec = s.security;
  CouplerSecurity out;
  for (const auto* svc : {&s.dem, &s.cfd}) {
    const auto& ss = svc == &s.dem ? sec.dem : sec.cfd;
    if (!ss.curve && svc->endpoint != "auto" && !isLoopbackEndpoint(svc->endpoint)) {
      (svc == &s.dem ? out.demPlainRemote : out.cfdPlainRemote) = true;
      log.warning("plain connection to " + svc->name + " at " + svc->endpoint +
                  " (security.curve = off, security.allow_plain_remote = true): neither "
                  "authenticated nor encrypted");
    }
  }
  if (!sec.anyCurve()) return out;
  wire::requireCurve("the coupler (security.curve = " + sec.mode + ")");
  const std::string couplerPublic = wire::curvePublicKey(sec.couplerSecretKey);

  const bool launchesCurve = (sec.dem.curve && s.dem.launch) || (sec.cfd.curve && s.cfd.launch);
  if (launchesCurve) {
    if (!sec.authorizedKeysFile.empty()) {
      bool listed = false;
      for (const auto& k : readAuthorisedKeys(sec.authorizedKeysFile))
        listed |= k.key == couplerPublic;
      if (!listed)
        throw configError(s.file + ": key 'security.authorized_keys' = '" + sec.authorizedKeysFile +
                          "' does not list the coupler's public key " + couplerPublic + " (of " +
                          sec.couplerSecretFile +
                          "): the services it launches would refuse it; expected a line with "
                          "that key");
      out.authorizedKeysFile = sec.authorizedKeysFile;
    } else {
      out.authorizedKeysFile = (fs::absolute(runDir) / "authorized_keys").string();
      std::ofstream f(out.authorizedKeysFile, std::ios::trunc);
      f << "# written by armorflow run: the launched services admit only this coupler\n"
        << couplerPublic << " coupler\n";
      if (!f) throw ioError("cannot write " + out.authorizedKeysFile);
    }
  }
  auto client = [&](const coupling::ServiceSettings& svc, const coupling::ServiceSecurity& ss,
                    const char* key, std::string& secretFile) {
    wire::CurveOptions c;
    if (!ss.curve) return c;
    if (svc.launch) {
      // A launched service must hold the secret of the key the coupler will demand.
      const std::string pub =
          wire::curvePublicKey(readCurveKeyFile(ss.secretKeyFile, KeyKind::Secret));
      if (pub != ss.publicKey)
        throw configError(s.file + ": keys 'services." + key + ".secret_key' = '" +
                          ss.secretKeyFile + "' and 'services." + key + ".public_key' = '" +
                          ss.publicKeyFile +
                          "' are not one key pair: the secret key's public key is " + pub +
                          ", the public key file holds " + ss.publicKey);
      secretFile = ss.secretKeyFile;
    }
    c.enabled = true;
    c.server = false;
    c.publicKey = couplerPublic;
    c.secretKey = sec.couplerSecretKey;
    c.serverKey = ss.publicKey;
    log.info("CURVE on the connection to " + svc.name + ": its key " + ss.publicKey + " (" +
             ss.publicKeyFile + "), the coupler's " + couplerPublic);
    return c;
  };
  out.dem = client(s.dem, sec.dem, "dem", out.demSecretFile);
  out.cfd = client(s.cfd, sec.cfd, "cfd", out.cfdSecretFile);
  return out;
}

}  // namespace armorflow::coupler
