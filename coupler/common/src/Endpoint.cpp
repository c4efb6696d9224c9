#include "armorflow/common/Endpoint.hpp"

#include <regex>

#include "armorflow/common/Error.hpp"

namespace armorflow {

namespace {
const std::regex& tcpPattern() {
  static const std::regex tcp(R"(^tcp://([A-Za-z0-9_.\-]+|\*|\[[0-9a-fA-F:]+\]):([0-9]{1,5})$)");
  return tcp;
}
}  // namespace

void checkEndpoint(const std::string& endpoint, const std::string& key) {
  static const std::regex ipc(R"(^ipc://[^\s]+$)");
  std::smatch m;
  if (std::regex_match(endpoint, m, tcpPattern())) {
    const int port = std::stoi(m[2]);
    if (port < 1 || port > 65535)
      throw configError("key '" + key + "' = '" + endpoint + "': port must be in [1, 65535]");
    return;
  }
  if (std::regex_match(endpoint, ipc)) return;
  throw configError("key '" + key + "' = '" + endpoint +
                    "': expected an endpoint tcp://HOST:PORT or ipc://PATH");
}

bool isLoopbackEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  std::smatch m;
  if (!std::regex_match(endpoint, m, tcpPattern())) return false;
  const std::string host = m[1];
  return host == "localhost" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

}  // namespace armorflow
