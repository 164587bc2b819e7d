#include "agent/cli/failover.h"

#include <chrono>
#include <cmath>
#include <optional>
#include <vector>

#include <spdlog/spdlog.h>

#include "agent/experiment/progress_bar.h"
#include "client/flags/number_checks.h"
#include "metrics/json_log.h"

namespace bootstrap::cli {

void AddServerWaitFlag(CLI::App& command, double& seconds) {
  command
      .add_option("--server-wait", seconds,
                  "Seconds to wait for a server after losing one (killed, restarted, "
                  "unreachable): reconnect with backoff, probing each --server in turn, then "
                  "rerun the lost trials from their seeds; 0 = fail at once")
      ->capture_default_str()
      ->check(pong::client::RealAtLeast(0.0));
}

p2p::Result<runtime::ServerFailover> ConnectWithFailover(const ServerPool& pool, size_t first,
                                                         const std::string& client_name,
                                                         double wait_seconds, AbsentServer absent,
                                                         const runtime::ServerLog& log) {
  std::vector<std::string> endpoints;
  for (size_t i = 0; i < pool.size(); ++i) endpoints.push_back(pool.endpoint(i));
  runtime::ReconnectPolicy policy;
  policy.wait = std::chrono::milliseconds(std::llround(wait_seconds * 1000));
  runtime::ConnectToServer connect = [&pool, client_name](size_t server,
                                                          std::optional<int> timeout_ms) {
    return pool.Connect(server, client_name, timeout_ms);
  };
  if (absent == AbsentServer::kWait) {
    return runtime::ServerFailover::ConnectOrWait(std::move(endpoints), first, std::move(connect),
                                                  policy, log);
  }
  return runtime::ServerFailover::Connect(std::move(endpoints), first, std::move(connect), policy);
}

runtime::ServerLog StderrServerLog() {
  if (pong::metrics::JsonLogFormat()) {
    return [](const std::string& line) { spdlog::warn("{}", line); };
  }
  return [](const std::string& line) { experiment::PrintLine(stderr, line); };
}

}  // namespace bootstrap::cli
