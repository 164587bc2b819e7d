#include "pong/client/stream_subscriber.h"

#include <fmt/format.h>

#include <chrono>
#include <zmq.hpp>

#include "client/embedding/zmq_context.h"
#include "client/src/curve_socket.h"

namespace pong::client {

struct StreamSubscriber::Impl {
  explicit Impl(Context c)
      : context(std::move(c)), socket(context.native().zmq, zmq::socket_type::sub) {}

  Context context;  // declared before the socket: outlives it
  zmq::socket_t socket;
};

StreamSubscriber::StreamSubscriber(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StreamSubscriber::StreamSubscriber(StreamSubscriber&&) noexcept = default;
StreamSubscriber& StreamSubscriber::operator=(StreamSubscriber&&) noexcept = default;
StreamSubscriber::~StreamSubscriber() = default;

p2p::Result<StreamSubscriber> StreamSubscriber::Connect(const std::string& stream_endpoint,
                                                        std::optional<uint64_t> world_id,
                                                        const ClientOptions& options) {
  if (auto s = CheckCurveKeys(options.server_public_key, options.client_secret_key); !s.ok()) {
    return s;
  }
  try {
    auto impl = std::make_unique<Impl>(options.context ? *options.context : Context());
    impl->socket.set(zmq::sockopt::linger, 0);
    ApplyCurveKeys(impl->socket, options.server_public_key, options.client_secret_key);
    const std::string topic = world_id ? fmt::format("world/{}/", *world_id) : "world/";
    impl->socket.set(zmq::sockopt::subscribe, topic);
    impl->socket.connect(stream_endpoint);
    return StreamSubscriber(std::move(impl));
  } catch (const zmq::error_t& e) {
    return p2p::InvalidArgument(
        fmt::format("cannot subscribe to '{}': {}", stream_endpoint, e.what()));
  }
}

std::optional<pong::v1::StreamFrame> StreamSubscriber::Next(int timeout_ms) {
  try {
    zmq::pollitem_t item{impl_->socket.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(timeout_ms));
    if (!(item.revents & ZMQ_POLLIN)) return std::nullopt;
    zmq::message_t topic;
    zmq::message_t body;
    if (!impl_->socket.recv(topic, zmq::recv_flags::dontwait)) return std::nullopt;
    if (!topic.more() || !impl_->socket.recv(body, zmq::recv_flags::dontwait)) {
      return std::nullopt;
    }
    pong::v1::StreamFrame frame;
    if (!frame.ParseFromArray(body.data(), static_cast<int>(body.size()))) return std::nullopt;
    return frame;
  } catch (const zmq::error_t&) {
    return std::nullopt;
  }
}

}  // namespace pong::client
