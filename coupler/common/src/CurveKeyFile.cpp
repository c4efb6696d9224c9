#include "armorflow/common/CurveKeyFile.hpp"

#include <sys/stat.h>

#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "armorflow/common/Error.hpp"

namespace armorflow {
namespace {

// The Z85 alphabet of ZeroMQ RFC 32. Only the validity check lives here (this library has no
// ZeroMQ); the decoding itself is zmq_z85_decode's, in armorflow::wire.
constexpr const char* kZ85 =
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

struct KeyLine {
  std::string key, name;
  int line = 0;
};

std::string describe(const std::string& text) {
  std::string shown = text.size() > 60 ? text.substr(0, 57) + "..." : text;
  std::ostringstream o;
  o << "'" << shown << "' (" << text.size() << " characters)";
  return o.str();
}

// Non-comment, non-blank lines split into the first word and the rest. '#' is a Z85 character,
// but never the first one of a key (84 x 85^4 > 2^32), so a word starting with '#' is a comment.
std::vector<KeyLine> keyLines(const std::string& path, const char* what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw configError(std::string(what) + " '" + path + "' does not exist (" +
                      std::strerror(errno) +
                      "); create keys with `armorflow keygen --out DIR --name NAME` "
                      "(docs/security.md)");
  if (!S_ISREG(st.st_mode))
    throw configError(std::string(what) + " '" + path + "' is not a regular file");
  std::ifstream in(path);
  if (!in) throw configError(std::string(what) + " '" + path + "' cannot be read");
  std::vector<KeyLine> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    std::istringstream words(line);
    KeyLine k;
    k.line = n;
    if (!(words >> k.key)) continue;
    if (k.key[0] == '#') continue;
    std::getline(words >> std::ws, k.name);
    while (!k.name.empty() && std::isspace(static_cast<unsigned char>(k.name.back())))
      k.name.pop_back();
    out.push_back(std::move(k));
  }
  return out;
}

void checkKey(const std::string& path, const KeyLine& k) {
  if (!isZ85Key(k.key))
    throw configError(path + ":" + std::to_string(k.line) + ": " + describe(k.key) +
                      " is not a CURVE key: expected 40 characters of Z85 (ZeroMQ RFC 32), as "
                      "written by `armorflow keygen`");
}

}  // namespace

bool isZ85Key(const std::string& text) {
  if (text.size() != 40) return false;
  for (std::size_t g = 0; g < 40; g += 5) {
    std::uint64_t value = 0;
    for (std::size_t i = g; i < g + 5; ++i) {
      const char* p = text[i] == '\0' ? nullptr : std::strchr(kZ85, text[i]);
      if (!p) return false;
      value = value * 85 + static_cast<std::uint64_t>(p - kZ85);
    }
    if (value > 0xFFFFFFFFULL) return false;
  }
  return true;
}

std::string readCurveKeyFile(const std::string& path, KeyKind kind) {
  const char* what = kind == KeyKind::Secret ? "secret key file" : "public key file";
  const auto lines = keyLines(path, what);
  if (lines.size() != 1)
    throw configError(std::string(what) + " '" + path + "' holds " + std::to_string(lines.size()) +
                      " keys: expected exactly one");
  checkKey(path, lines[0]);
  if (kind == KeyKind::Secret) {
    if (!lines[0].name.empty())
      throw configError(path + ":" + std::to_string(lines[0].line) +
                        ": unexpected text after the secret key: expected the key alone");
    struct stat st {};
    ::stat(path.c_str(), &st);
    if (st.st_mode & (S_IRWXG | S_IRWXO)) {
      std::ostringstream mode;
      mode << std::oct << (st.st_mode & 0777);
      throw configError(std::string(what) + " '" + path + "' has mode 0" + mode.str() +
                        ": expected no access for group and others (chmod 600 '" + path + "')");
    }
  }
  return lines[0].key;
}

std::vector<AuthorisedKey> readAuthorisedKeys(const std::string& path) {
  const auto lines = keyLines(path, "authorised-keys file");
  if (lines.empty())
    throw configError("authorised-keys file '" + path +
                      "' lists no key: expected lines '<Z85 public key> [name]'");
  std::vector<AuthorisedKey> keys;
  std::set<std::string> seen;
  for (const auto& l : lines) {
    checkKey(path, l);
    if (!seen.insert(l.key).second)
      throw configError(path + ":" + std::to_string(l.line) + ": key " + l.key +
                        " is listed twice");
    keys.push_back({l.key, l.name, l.line});
  }
  return keys;
}

}  // namespace armorflow
