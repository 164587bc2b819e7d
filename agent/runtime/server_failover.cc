#include "agent/runtime/server_failover.h"

#include <algorithm>
#include <thread>
#include <utility>

#include <fmt/format.h>

#include "agent/runtime/trial.h"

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

p2p::Result<ServerFailover> ServerFailover::ConnectOrWait(std::vector<std::string> endpoints,
                                                          size_t first, ConnectToServer connect,
                                                          ReconnectPolicy policy,
                                                          const ServerLog& log) {
  auto connected = Connect(endpoints, first, connect, policy);
  if (connected.ok() || connected.status().code() != p2p::StatusCode::kUnavailable ||
      policy.wait <= milliseconds(0)) {
    return connected;
  }
  if (log)
    log(fmt::format("server {} does not answer: {}", endpoints[first],
                    connected.status().message()));
  auto found = WaitForServer(endpoints, first, connect, policy, log);
  if (!found.ok()) return found.status();
  return ServerFailover(std::move(endpoints), found->first, std::move(connect), policy,
                        std::move(found->second));
}

bool ServerFailover::waits() const { return connect_ && policy_.wait > milliseconds(0); }

p2p::Status ServerFailover::Reconnect(const ServerLog& log) {
  if (!waits()) {
    return p2p::Unavailable(fmt::format("no wait for a server after a loss: {}", Join(endpoints_)));
  }
  auto found = WaitForServer(endpoints_, current_, connect_, policy_, log);
  if (!found.ok()) return found.status();
  current_ = found->first;
  client_ = std::move(found->second);
  return p2p::Status::Ok();
}

p2p::Result<std::pair<size_t, pong::client::Client>> ServerFailover::WaitForServer(
    const std::vector<std::string>& endpoints, size_t from, const ConnectToServer& connect,
    const ReconnectPolicy& policy, const ServerLog& log) {
  const auto say = [&log](const std::string& line) {
    if (log) log(line);
  };
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + policy.wait;
  say(fmt::format("waiting up to {:.0f} s for a server: {}", Seconds(policy.wait),
                  Join(endpoints)));
  milliseconds delay = std::max(policy.first_delay, milliseconds(1));
  std::string refused;  // a server that answered with an error, e.g. another protocol version
  while (true) {
    for (size_t k = 0; k < endpoints.size(); ++k) {
      const size_t i = (from + k) % endpoints.size();
      const Clock::time_point probe_start = Clock::now();
      if (probe_start >= deadline) {
        return p2p::Unavailable(fmt::format("no server answered within {:.0f} s: {}{}",
                                            Seconds(policy.wait), Join(endpoints), refused));
      }
      const milliseconds window = std::clamp(
          std::chrono::duration_cast<milliseconds>(deadline - probe_start), milliseconds(1), delay);
      auto probe = connect(i, static_cast<int>(window.count()));
      if (probe.ok()) {
        auto client = connect(i, std::nullopt);
        if (client.ok()) {
          say(fmt::format("server {} answers after {:.1f} s", endpoints[i],
                          Seconds(Clock::now() - start)));
          return std::pair<size_t, pong::client::Client>(i, std::move(client).value());
        }
        probe = client.status();
      }
      if (probe.status().code() != p2p::StatusCode::kUnavailable) {
        refused = fmt::format(" ({} answered: {})", endpoints[i], probe.status().message());
      }
      std::this_thread::sleep_until(std::min(probe_start + window, deadline));
    }
    delay = std::min(delay * 2, std::max(policy.max_delay, delay));
  }
}

p2p::Status RunWithFailover(ServerFailover& servers, const std::string& what,
                            const std::function<p2p::Status(pong::client::Client&)>& step,
                            const ServerLog& log) {
  const auto say = [&log](const std::string& line) {
    if (log) log(line);
  };
  for (int reruns = 0;; ++reruns) {
    p2p::Status status = step(servers.client());
    if (status.ok() || !LostServer(status)) return status;
    const std::string lost = status.message();
    say(fmt::format("server lost: {} on {}: {}", what, servers.endpoint(), lost));
    if (!servers.waits()) return status;
    if (reruns == servers.policy().max_reruns) {
      return p2p::Unavailable(
          fmt::format("{}; lost with its server {} times, not run again", lost, reruns + 1));
    }
    if (auto back = servers.Reconnect(log); !back.ok()) {
      return p2p::Unavailable(lost + "; " + back.message());
    }
    say(fmt::format("rerun: {} on {}", what, servers.endpoint()));
  }
}

}  // namespace bootstrap::runtime
