#pragma once

// bootstrap-agent experiment --metrics HOST:PORT: the run's progress served in Prometheus'
// text format (metrics/, docs/METRICS.md) while it runs: units of the shard and done, world
// steps, steps per second since the start, trials rerun after a lost server, build info.

#include <CLI/CLI.hpp>

#include <chrono>
#include <memory>
#include <string>

#include "agent/experiment/experiment_runner.h"
#include "metrics/metrics_server.h"
#include "metrics/registry.h"

namespace bootstrap::cli {

struct MetricsFlags {
  std::string address;        // --metrics; empty = none
  bool allow_remote = false;  // --metrics-allow-remote
};
void AddMetricsFlags(CLI::App& command, MetricsFlags& flags);

class ExperimentMetrics {
 public:
  // Serves `counters` (borrowed) for experiment `name`; nullptr without --metrics.
  static p2p::Result<std::unique_ptr<ExperimentMetrics>> Serve(
      const MetricsFlags& flags, const experiment::RunCounters& counters, const std::string& name);
  std::string url() const { return server_->url(); }

 private:
  ExperimentMetrics() = default;
  pong::metrics::Registry registry_;
  std::unique_ptr<pong::metrics::MetricsServer> server_;
};

}  // namespace bootstrap::cli
