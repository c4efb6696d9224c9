#include "armorflow/coupling/DurableFile.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "armorflow/common/Error.hpp"

namespace armorflow::coupling {

std::string partName(const std::string& path) { return path + ".part"; }

void fsyncPath(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw ioError("cannot open " + path + " to flush it to disk: " + std::strerror(errno));
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    throw ioError("cannot flush " + path + " to disk (fsync): " + std::strerror(e));
  }
  ::close(fd);
}

void commitFile(const std::string& tmp, const std::string& path) {
  fsyncPath(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw ioError("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
  std::string dir = std::filesystem::path(path).parent_path().string();
  fsyncPath(dir.empty() ? "." : dir);
}

void writeFileDurably(const std::string& path, std::string_view bytes) {
  const std::string tmp = partName(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw ioError("cannot write " + tmp + " (" + std::to_string(bytes.size()) + " bytes)");
  }
  commitFile(tmp, path);
}

std::uint32_t crc32Of(std::string_view bytes) {
  uLong c = ::crc32(0L, Z_NULL, 0);
  const auto* p = reinterpret_cast<const Bytef*>(bytes.data());
  std::size_t left = bytes.size();
  while (left > 0) {  // zlib takes a uInt length
    const auto n = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
    c = ::crc32(c, p, n);
    p += n;
    left -= n;
  }
  return static_cast<std::uint32_t>(c);
}

}  // namespace armorflow::coupling
