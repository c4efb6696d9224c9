#pragma once
// Key files of ZeroMQ CURVE (docs/security.md), read without ZeroMQ so that the configuration
// can be checked (`armorflow check`) by code that has no transport. A key is 32 bytes written as
// 40 characters of Z85 (ZeroMQ RFC 32). Files are text; blank lines and lines starting with '#'
// are comments ('#' is a Z85 character, but no key starts with it).
//   NAME.key         the public key: one line "<Z85> [name]"; the same format as an
//                    authorised-keys file with one entry, so `cat NAME.key >> authorized_keys`
//   NAME.key_secret  the secret key: one line "<Z85>"; must not be readable by group or others
//   authorized_keys  any number of lines "<Z85> [name]"
// Every problem throws Error(Config) naming the file (and line), the value and what was expected.
#include <string>
#include <vector>

namespace armorflow {

// True for 40 characters of the Z85 alphabet whose 5-character groups each encode a value below
// 2^32 (i.e. text that zmq_z85_decode turns into exactly 32 bytes).
bool isZ85Key(const std::string& text);

struct AuthorisedKey {
  std::string key;   // Z85
  std::string name;  // the rest of the line ("" if none)
  int line = 0;      // in the file
};

enum class KeyKind { Public, Secret };

// The one key of a public (.key) or secret (.key_secret) file. A secret file with permissions
// for group or others is refused (like ssh), since anyone who reads it can impersonate its owner.
std::string readCurveKeyFile(const std::string& path, KeyKind kind);

// Every key of an authorised-keys file (at least one; duplicates are refused).
std::vector<AuthorisedKey> readAuthorisedKeys(const std::string& path);

}  // namespace armorflow
