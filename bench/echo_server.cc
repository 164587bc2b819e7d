#include "bench/echo_server.h"

#include <fmt/format.h>

#include <cstring>
#include <vector>

namespace pong::bench {

p2p::Result<std::unique_ptr<EchoServer>> EchoServer::Start(zmq::context_t& context,
                                                           const std::string& endpoint,
                                                           int busy_poll_us) {
  zmq::socket_t router(context, zmq::socket_type::router);
  router.set(zmq::sockopt::linger, 0);
  router.set(zmq::sockopt::rcvtimeo, 100);
  try {
    router.bind(endpoint);
  } catch (const zmq::error_t& e) {
    return p2p::Unavailable(
        fmt::format("bare echo server: cannot bind {}: {}", endpoint, e.what()));
  }
  std::unique_ptr<EchoServer> server(new EchoServer(std::move(router), busy_poll_us));
  server->thread_ = std::thread([s = server.get()] { s->Serve(); });
  return server;
}

EchoServer::EchoServer(zmq::socket_t router, int busy_poll_us)
    : router_(std::move(router)),
      endpoint_(router_.get(zmq::sockopt::last_endpoint)),
      busy_poll_(busy_poll_us) {}

bool EchoServer::Receive(zmq::message_t& part) {
  if (busy_poll_.count() > 0) {
    const auto until = std::chrono::steady_clock::now() + busy_poll_;
    do {
      if (router_.recv(part, zmq::recv_flags::dontwait)) return true;
    } while (std::chrono::steady_clock::now() < until);
  }
  return router_.recv(part).has_value();
}

EchoServer::~EchoServer() {
  stop_ = true;
  thread_.join();
}

void EchoServer::WriteRequest(uint32_t reply_bytes, std::span<uint8_t> request) {
  for (size_t i = 0; i < 4; ++i) request[i] = static_cast<uint8_t>(reply_bytes >> (8 * i));
}

void EchoServer::Serve() {
  std::vector<uint8_t> payload;
  while (!stop_) {
    zmq::message_t identity;
    zmq::message_t body;
    if (!Receive(identity) || !identity.more() || !router_.recv(body)) continue;
    uint32_t reply_bytes = 0;
    const auto* bytes = static_cast<const uint8_t*>(body.data());
    for (size_t i = 0; i < 4 && i < body.size(); ++i) {
      reply_bytes |= static_cast<uint32_t>(bytes[i]) << (8 * i);
    }
    if (payload.size() < reply_bytes) payload.resize(reply_bytes, 0x5a);
    zmq::message_t reply(reply_bytes);
    if (reply_bytes > 0) std::memcpy(reply.data(), payload.data(), reply_bytes);
    router_.send(identity, zmq::send_flags::sndmore);
    router_.send(reply, zmq::send_flags::none);
  }
}

}  // namespace pong::bench
