#pragma once
// The ZAP handler of a CURVE service (ZeroMQ RFC 27): a REP socket bound at
// inproc://zeromq.zap.01 in the service's context, served by its own thread. libzmq asks it,
// after a client has proved that it holds the secret of the public key it presents, whether
// that key may connect; it admits only the keys of the authorised-keys file (status 200) and
// refuses every other (400). Decisions go to the AccessLog with the peer's address and key.
//
// It must exist before the service's socket binds and outlive it: libzmq admits every client
// when no ZAP handler is bound in the context. A request it cannot parse is answered 500
// (refused), so every failure refuses.
#include <zmq.hpp>

#include <atomic>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "armorflow/common/CurveKeyFile.hpp"
#include "armorflow/wire/AccessLog.hpp"

namespace armorflow::wire {

class ZapHandler {
 public:
  // `keysFile` is only named in the refusal messages.
  ZapHandler(zmq::context_t& ctx, const std::vector<AuthorisedKey>& keys, std::string keysFile,
             AccessLog& access);
  ~ZapHandler();
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;
  long requests() const { return requests_.load(); }

 private:
  void serve();
  void answer(std::vector<zmq::message_t>& request);
  zmq::socket_t socket_;
  std::map<std::string, std::string> keys_;  // Z85 -> name
  std::string keysFile_;
  AccessLog& access_;
  std::atomic<bool> stop_{false};
  std::atomic<long> requests_{0};
  std::thread thread_;
};

}  // namespace armorflow::wire
