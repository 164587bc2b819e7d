#include "client/src/in_process_transport.h"

#include <fmt/format.h>

#include <atomic>

namespace pong::client {
namespace {

// "inproc-<n>", n counting the in-process connections of this process: only its uniqueness
// matters (the server knows the caller by it), never its value.
std::string NewConnectionName() {
  static std::atomic<uint64_t> counter{0};
  return fmt::format("inproc-{}", counter.fetch_add(1, std::memory_order_relaxed));
}

}  // namespace

InProcessTransport::InProcessTransport(std::string endpoint,
                                       std::weak_ptr<InProcessService> service)
    : endpoint_(std::move(endpoint)), service_(std::move(service)), name_(NewConnectionName()) {}

p2p::Status InProcessTransport::Gone() const {
  return p2p::Unavailable(fmt::format(
      "server unavailable at {}: the in-process server was stopped; connect to a running one",
      endpoint_));
}

p2p::Status InProcessTransport::Send(const pong::v1::Request& request) {
  const std::shared_ptr<InProcessService> service = service_.lock();
  if (service == nullptr) return Gone();
  std::unique_ptr<pong::v1::Response> response;
  if (spare_.empty()) {
    response = std::make_unique<pong::v1::Response>();
  } else {
    response = std::move(spare_.back());
    spare_.pop_back();
  }
  // The service bounds what is queued unread by its bytes, so the waiting replies' sizes are
  // known from here on. Each Send sizes the reply before it, so only the newest can be unsized.
  if (!queued_.empty() && !queued_.back().bytes) {
    queued_.back().bytes = queued_.back().response->ByteSizeLong();
    queued_bytes_ += *queued_.back().bytes;
  }
  service->Handle(request, name_, queued_.size(), queued_bytes_, *response);
  queued_.push_back(Queued{std::move(response), std::nullopt});
  return p2p::Status::Ok();
}

p2p::Status InProcessTransport::Receive(pong::v1::Response*& reply) {
  if (received_ != nullptr) spare_.push_back(std::move(received_));
  if (queued_.empty()) {
    if (service_.expired()) return Gone();
    return p2p::Unavailable(fmt::format(
        "no reply from {}: every request sent on this connection was answered already", endpoint_));
  }
  queued_bytes_ -= queued_.front().bytes.value_or(0);
  received_ = std::move(queued_.front().response);
  queued_.pop_front();
  reply = received_.get();
  return p2p::Status::Ok();
}

}  // namespace pong::client
