#pragma once
// ZeroMQ CURVE (RFC 26, CurveZMQ) for the coupler <-> service connections (docs/security.md).
// The service binds and is the CURVE server: its ZAP handler (ZapHandler.hpp) admits only the
// public keys of its authorised-keys file. The coupler connects and is the CURVE client: it
// knows the service's public key, so a program without the matching secret cannot pose as the
// service. Keys are 40-character Z85 strings (armorflow/common/CurveKeyFile.hpp reads the files).
#include <string>

namespace armorflow::wire {

// The CURVE settings of one socket. Disabled = ZeroMQ's NULL mechanism (plain).
struct CurveOptions {
  bool enabled = false;
  bool server = false;    // true: the service side (ZAP authenticates the clients)
  std::string publicKey;  // this end's key pair, Z85
  std::string secretKey;
  std::string serverKey;  // client only: the public key the server must prove it holds
};

// zmq_has("curve"): false when libzmq was built without libsodium/tweetnacl.
bool curveAvailable();
// Throws Error(Config) naming `who` and what to do when CURVE is not available.
void requireCurve(const std::string& who);

struct CurveKeyPair {
  std::string publicKey, secretKey;  // Z85
};
CurveKeyPair generateCurveKeyPair();  // zmq_curve_keypair
// The public key that belongs to a secret key (zmq_curve_public); throws Error(Config) for text
// that is not a Z85 key.
std::string curvePublicKey(const std::string& secretKey);

struct KeyPairFiles {
  std::string publicFile, secretFile;
  std::string publicKey;
};
// Writes DIR/NAME.key (public, mode 0644) and DIR/NAME.key_secret (mode 0600), creating DIR
// (mode 0700) if needed. Refuses to overwrite either file: Error(Io) naming it.
KeyPairFiles writeCurveKeyPair(const std::string& dir, const std::string& name);

}  // namespace armorflow::wire
