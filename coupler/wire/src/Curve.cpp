#include "armorflow/wire/Curve.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "armorflow/common/CurveKeyFile.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::wire {
namespace fs = std::filesystem;

bool curveAvailable() { return zmq_has("curve") == 1; }

void requireCurve(const std::string& who) {
  if (curveAvailable()) return;
  int major = 0, minor = 0, patch = 0;
  zmq_version(&major, &minor, &patch);
  throw configError(who + " needs ZeroMQ CURVE, but this libzmq " + std::to_string(major) + "." +
                    std::to_string(minor) + "." + std::to_string(patch) +
                    " was built without it (zmq_has(\"curve\") is false). Install a libzmq built "
                    "with libsodium (Debian: libzmq5), or run on loopback endpoints only "
                    "(docs/security.md)");
}

CurveKeyPair generateCurveKeyPair() {
  requireCurve("armorflow keygen");
  char pub[41] = {}, sec[41] = {};
  if (zmq_curve_keypair(pub, sec) != 0)
    throw Error(ExitCode::Internal,
                std::string("zmq_curve_keypair failed: ") + zmq_strerror(zmq_errno()));
  return {pub, sec};
}

std::string curvePublicKey(const std::string& secretKey) {
  if (!isZ85Key(secretKey)) throw configError("'" + secretKey + "' is not a Z85 CURVE key");
  char pub[41] = {};
  if (zmq_curve_public(pub, secretKey.c_str()) != 0)
    throw configError("cannot derive a public key from the secret key (" +
                      std::string(zmq_strerror(zmq_errno())) + ")");
  return pub;
}

namespace {
void writeNew(const std::string& path, const std::string& text, mode_t mode) {
  // O_EXCL: never overwrite a key (a lost secret cannot be recovered, a replaced public key
  // silently locks its owner out).
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) {
    if (errno == EEXIST)
      throw ioError("'" + path +
                    "' exists: refusing to overwrite a key (remove it first, or choose "
                    "another --name)");
    throw ioError("cannot create '" + path + "': " + std::strerror(errno));
  }
  ::fchmod(fd, mode);  // not subject to the umask
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw ioError("cannot write '" + path + "': " + why);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0)
    throw ioError("cannot write '" + path + "': " + std::strerror(errno));
}
}  // namespace

KeyPairFiles writeCurveKeyPair(const std::string& dir, const std::string& name) {
  if (name.empty() || name.find('/') != std::string::npos || name[0] == '.')
    throw Error(
        ExitCode::Usage,
        "--name '" + name + "': expected a plain file name (no '/', not starting with '.')");
  std::error_code ec;
  if (!fs::exists(dir)) {
    fs::create_directories(dir, ec);
    if (ec) throw ioError("cannot create the key folder '" + dir + "': " + ec.message());
    ::chmod(dir.c_str(), 0700);
  } else if (!fs::is_directory(dir)) {
    throw ioError("'" + dir + "' is not a folder");
  }
  const CurveKeyPair kp = generateCurveKeyPair();
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", std::localtime(&now));
  KeyPairFiles f;
  f.publicFile = (fs::path(dir) / (name + ".key")).string();
  f.secretFile = (fs::path(dir) / (name + ".key_secret")).string();
  f.publicKey = kp.publicKey;
  // The secret first: a failure leaves no public key without its secret.
  writeNew(f.secretFile,
           "# ArmorFlow CURVE secret key '" + name + "' (Z85), written " + stamp +
               " by armorflow keygen.\n# Keep it private (mode 0600); its public key is " + name +
               ".key.\n" + kp.secretKey + "\n",
           0600);
  writeNew(f.publicFile,
           "# ArmorFlow CURVE public key '" + name + "' (Z85), written " + stamp +
               " by armorflow keygen.\n# Append this file to an authorized_keys file to admit "
               "its owner.\n" +
               kp.publicKey + " " + name + "\n",
           0644);
  return f;
}

}  // namespace armorflow::wire
