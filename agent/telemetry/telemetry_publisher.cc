#include "agent/telemetry/telemetry_publisher.h"

#include <fmt/format.h>

#include <zmq.hpp>

namespace bootstrap::telemetry {

struct TelemetryPublisher::Socket {
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::xpub};
};

p2p::Result<std::unique_ptr<TelemetryPublisher>> TelemetryPublisher::Bind(
    const std::string& endpoint) {
  auto socket = std::make_unique<Socket>();
  std::string bound;
  try {
    socket->socket.set(zmq::sockopt::sndhwm, kSendQueueMessages);
    socket->socket.set(zmq::sockopt::linger, 0);
    socket->socket.bind(endpoint);
    bound = socket->socket.get(zmq::sockopt::last_endpoint);
  } catch (const zmq::error_t& e) {
    return p2p::InvalidArgument(
        fmt::format("--telemetry {}: cannot bind ({}); give e.g. tcp://127.0.0.1:5560 or "
                    "ipc:///tmp/agent-telemetry",
                    endpoint, e.what()));
  }
  return std::unique_ptr<TelemetryPublisher>(
      new TelemetryPublisher(std::move(socket), std::move(bound)));
}

TelemetryPublisher::TelemetryPublisher(std::unique_ptr<Socket> socket, std::string endpoint)
    : socket_(std::move(socket)), endpoint_(std::move(endpoint)) {}

TelemetryPublisher::~TelemetryPublisher() = default;

std::string TelemetryPublisher::Topic(uint64_t world_id) {
  return fmt::format("world/{}/", world_id);
}

void TelemetryPublisher::ReadSubscriptions() {
  // XPUB hands each subscription over as a message: 1 then the prefix, and 0 then the prefix
  // when it is dropped (the first subscription and the last unsubscription of a prefix).
  zmq::message_t event;
  while (socket_->socket.recv(event, zmq::recv_flags::dontwait)) {
    if (event.empty()) continue;
    const auto* bytes = static_cast<const char*>(event.data());
    std::string prefix(bytes + 1, event.size() - 1);
    if (bytes[0] == 1) {
      subscriptions_.insert(std::move(prefix));
    } else if (const auto it = subscriptions_.find(prefix); it != subscriptions_.end()) {
      subscriptions_.erase(it);
    }
  }
}

bool TelemetryPublisher::Wanted(std::string_view topic) {
  p2p::MutexLock lock(mutex_);
  if (calls_++ % kSubscriptionCheckCalls == 0) ReadSubscriptions();
  for (const auto& prefix : subscriptions_) {
    if (topic.starts_with(prefix)) return true;
  }
  return false;
}

void TelemetryPublisher::Publish(std::string_view topic,
                                 const pong::telemetry::v1::Telemetry& message) {
  p2p::MutexLock lock(mutex_);
  message.SerializeToString(&buffer_);
  // PUB never blocks on a full queue: ZeroMQ drops the message instead; DONTWAIT makes the
  // drop visible as a failed send, which is counted.
  const auto sent_topic = socket_->socket.send(
      zmq::buffer(topic), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
  if (!sent_topic) {
    ++dropped_;
    return;
  }
  (void)socket_->socket.send(zmq::buffer(buffer_), zmq::send_flags::dontwait);
  ++published_;
}

uint64_t TelemetryPublisher::published() const {
  p2p::MutexLock lock(mutex_);
  return published_;
}

uint64_t TelemetryPublisher::dropped() const {
  p2p::MutexLock lock(mutex_);
  return dropped_;
}

}  // namespace bootstrap::telemetry
