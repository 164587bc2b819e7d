#include "pong/client/context.h"

#include <fmt/format.h>

#include <map>

#include "client/embedding/zmq_context.h"
#include "common/mutex.h"

namespace pong::client {

// The in-process services offered in one context, by endpoint.
struct Context::Offers {
  p2p::Mutex mutex;
  std::map<std::string, std::weak_ptr<InProcessService>, std::less<>> services GUARDED_BY(mutex);
};

Context::Context() : native_(std::make_shared<Native>()), offers_(std::make_shared<Offers>()) {}

p2p::Status Context::Offer(const std::string& endpoint,
                           std::weak_ptr<InProcessService> service) const {
  const p2p::MutexLock lock(offers_->mutex);
  auto [it, added] = offers_->services.try_emplace(endpoint, service);
  if (!added) {
    if (!it->second.expired()) {
      return p2p::FailedPrecondition(
          fmt::format("another in-process server is offered at {} in this context", endpoint));
    }
    it->second = std::move(service);
  }
  return p2p::Status::Ok();
}

void Context::Withdraw(const std::string& endpoint) const {
  const p2p::MutexLock lock(offers_->mutex);
  offers_->services.erase(endpoint);
}

std::shared_ptr<InProcessService> Context::Offered(const std::string& endpoint) const {
  const p2p::MutexLock lock(offers_->mutex);
  const auto it = offers_->services.find(endpoint);
  return it == offers_->services.end() ? nullptr : it->second.lock();
}

}  // namespace pong::client
