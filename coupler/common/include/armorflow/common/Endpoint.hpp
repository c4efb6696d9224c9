#pragma once
#include <string>

namespace armorflow {
// Checks "tcp://HOST:PORT" / "ipc://PATH"; throws Error(Config) naming `key` otherwise.
void checkEndpoint(const std::string& endpoint, const std::string& key);
// True for tcp endpoints on a loopback address (127.0.0.0/8, localhost, [::1]) and ipc.
bool isLoopbackEndpoint(const std::string& endpoint);
}  // namespace armorflow
