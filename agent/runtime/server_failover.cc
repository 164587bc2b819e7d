#include "agent/runtime/server_failover.h"

#include <algorithm>
#include <thread>
#include <utility>

#include <fmt/format.h>

namespace bootstrap::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::string Join(const std::vector<std::string>& endpoints) {
  std::string joined;
  for (const std::string& e : endpoints) joined += (joined.empty() ? "" : ", ") + e;
  return joined;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

ServerFailover::ServerFailover(pong::client::Client client)
    : endpoints_{client.endpoint()}, policy_{.wait = milliseconds(0)}, client_(std::move(client)) {}

ServerFailover::ServerFailover(std::vector<std::string> endpoints, size_t current,
                               ConnectToServer connect, ReconnectPolicy policy,
                               pong::client::Client client)
    : endpoints_(std::move(endpoints)),
      current_(current),
      connect_(std::move(connect)),
      policy_(policy),
      client_(std::move(client)) {}

ServerFailover::ServerFailover(ServerFailover&&) noexcept = default;
ServerFailover& ServerFailover::operator=(ServerFailover&&) noexcept = default;
ServerFailover::~ServerFailover() = default;

p2p::Result<ServerFailover> ServerFailover::Connect(std::vector<std::string> endpoints,
                                                    size_t first, ConnectToServer connect,
                                                    ReconnectPolicy policy) {
  if (first >= endpoints.size()) {
    return p2p::InvalidArgument(
        fmt::format("server {} of {} does not exist", first, endpoints.size()));
  }
  auto client = connect(first, std::nullopt);
  if (!client.ok()) return client.status();
  return ServerFailover(std::move(endpoints), first, std::move(connect), policy,
                        std::move(client).value());
}

bool ServerFailover::waits() const { return connect_ && policy_.wait > milliseconds(0); }

p2p::Status ServerFailover::Reconnect(const ServerLog& log) {
  const auto say = [&log](const std::string& line) {
    if (log) log(line);
  };
  if (!waits()) {
    return p2p::Unavailable(fmt::format("no wait for a server after a loss: {}", Join(endpoints_)));
  }
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + policy_.wait;
  say(fmt::format("waiting up to {:.0f} s for a server: {}", Seconds(policy_.wait),
                  Join(endpoints_)));
  milliseconds delay = std::max(policy_.first_delay, milliseconds(1));
  std::string refused;  // a server that answered with an error, e.g. another protocol version
  while (true) {
    for (size_t k = 0; k < endpoints_.size(); ++k) {
      const size_t i = (current_ + k) % endpoints_.size();
      const Clock::time_point probe_start = Clock::now();
      if (probe_start >= deadline) {
        return p2p::Unavailable(fmt::format("no server answered within {:.0f} s: {}{}",
                                            Seconds(policy_.wait), Join(endpoints_), refused));
      }
      const milliseconds window = std::clamp(
          std::chrono::duration_cast<milliseconds>(deadline - probe_start), milliseconds(1), delay);
      auto probe = connect_(i, static_cast<int>(window.count()));
      if (probe.ok()) {
        auto client = connect_(i, std::nullopt);
        if (client.ok()) {
          client_ = std::move(client).value();
          current_ = i;
          say(fmt::format("server {} answers after {:.1f} s", endpoints_[i],
                          Seconds(Clock::now() - start)));
          return p2p::Status::Ok();
        }
        probe = client.status();
      }
      if (probe.status().code() != p2p::StatusCode::kUnavailable) {
        refused = fmt::format(" ({} answered: {})", endpoints_[i], probe.status().message());
      }
      std::this_thread::sleep_until(std::min(probe_start + window, deadline));
    }
    delay = std::min(delay * 2, std::max(policy_.max_delay, delay));
  }
}

}  // namespace bootstrap::runtime
