#include "armorflow/common/FileBytes.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "armorflow/common/Error.hpp"

namespace armorflow {

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ioError("cannot open " + path + ": " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw ioError("cannot read " + path);
  return s.str();
}

}  // namespace armorflow
