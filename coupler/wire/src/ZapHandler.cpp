#include "armorflow/wire/ZapHandler.hpp"

#include "armorflow/common/Error.hpp"

namespace armorflow::wire {

namespace {
constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";

std::string text(const zmq::message_t& m) { return std::string(m.data<char>(), m.size()); }
}  // namespace

ZapHandler::ZapHandler(zmq::context_t& ctx, const std::vector<AuthorisedKey>& keys,
                       std::string keysFile, AccessLog& access)
    : socket_(ctx, zmq::socket_type::rep), keysFile_(std::move(keysFile)), access_(access) {
  for (const auto& k : keys) keys_[k.key] = k.name;
  socket_.set(zmq::sockopt::linger, 0);
  try {
    socket_.bind(kZapEndpoint);
  } catch (const zmq::error_t& e) {
    throw Error(ExitCode::Internal,
                std::string("cannot bind the ZAP handler at ") + kZapEndpoint + ": " + e.what());
  }
  // The socket is used only by the thread from here on (the thread start is a full barrier).
  thread_ = std::thread([this] { serve(); });
}

ZapHandler::~ZapHandler() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void ZapHandler::serve() {
  while (!stop_.load()) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(100));
      if (!(item.revents & ZMQ_POLLIN)) continue;
      std::vector<zmq::message_t> request;
      while (true) {
        zmq::message_t f;
        if (!socket_.recv(f, zmq::recv_flags::dontwait)) break;
        const bool more = f.more();
        request.push_back(std::move(f));
        if (!more) break;
      }
      answer(request);
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      if (e.num() == ETERM) return;
      access_.refused("", "", std::string("ZAP handler error: ") + e.what());
    }
  }
}

void ZapHandler::answer(std::vector<zmq::message_t>& req) {
  ++requests_;
  // RFC 27 request: version, request id, domain, address, routing id, mechanism, credentials.
  std::string status = "500", statusText = "malformed ZAP request", userId;
  std::string address, key;
  if (req.size() >= 6 && text(req[0]) == "1.0") {
    address = text(req[3]);
    const std::string mechanism = text(req[5]);
    if (mechanism != "CURVE" || req.size() != 7 || req[6].size() != 32) {
      status = "400";
      statusText = "mechanism " + mechanism + " is not accepted: CURVE only";
      access_.refused(address, "", statusText);
    } else {
      char z85[41] = {};
      zmq_z85_encode(z85, req[6].data<std::uint8_t>(), 32);
      key = z85;
      if (const auto it = keys_.find(key); it != keys_.end()) {
        status = "200";
        statusText = "OK";
        userId = it->second.empty() ? key : it->second;
        access_.admitted(address, key, it->second);
      } else {
        status = "400";
        statusText = "key not authorised";
        access_.refused(address, key, "the key is not in the authorised keys (" + keysFile_ + ")");
      }
    }
  } else {
    access_.refused("", "", statusText);
  }
  // Reply: version, request id, status code, status text, user id, metadata.
  const std::string version = "1.0";
  const std::string requestId = req.size() > 1 ? text(req[1]) : std::string();
  const std::string frames[] = {version, requestId, status, statusText, userId, ""};
  for (std::size_t i = 0; i < 6; ++i)
    socket_.send(zmq::buffer(frames[i]),
                 i + 1 < 6 ? zmq::send_flags::sndmore : zmq::send_flags::none);
}

}  // namespace armorflow::wire
