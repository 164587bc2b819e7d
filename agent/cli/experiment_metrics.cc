#include "agent/cli/experiment_metrics.h"

namespace bootstrap::cli {

void AddMetricsFlags(CLI::App& command, MetricsFlags& flags) {
  command.add_option("--metrics", flags.address,
                     "Serve the run's progress for Prometheus at http://HOST:PORT/metrics, "
                     "e.g. 127.0.0.1:9465 (loopback unless --metrics-allow-remote)");
  command.add_flag("--metrics-allow-remote", flags.allow_remote,
                   "--metrics: allow a non-loopback HOST");
}

p2p::Result<std::unique_ptr<ExperimentMetrics>> ExperimentMetrics::Serve(
    const MetricsFlags& flags, const experiment::RunCounters& counters, const std::string& name) {
  if (flags.address.empty()) return std::unique_ptr<ExperimentMetrics>();
  std::unique_ptr<ExperimentMetrics> metrics(new ExperimentMetrics());
  auto& r = metrics->registry_;
  const pong::metrics::Labels labels{{"experiment", name}};
  r.AddGaugeFunction("pong_build_info", "Build information: always 1", [] { return 1.0; },
                     {{"program", "bootstrap-agent"}, {"version", P2P_VERSION}});
  r.AddGaugeFunction(
      "pong_experiment_units", "Units (trial, agent) of this shard",
      [&counters] { return static_cast<double>(counters.units_total.load()); }, labels);
  r.AddCounterFunction(
      "pong_experiment_units_done_total", "Units finished, those of an earlier run included",
      [&counters] { return static_cast<double>(counters.units_done.load()); }, labels);
  r.AddCounterFunction(
      "pong_experiment_steps_total", "World steps of the learning episodes run now",
      [&counters] { return static_cast<double>(counters.steps.load()); }, labels);
  const auto start = std::chrono::steady_clock::now();
  r.AddGaugeFunction(
      "pong_experiment_steps_per_second", "World steps per second since the run started",
      [&counters, start] {
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return seconds > 0 ? static_cast<double>(counters.steps.load()) / seconds : 0.0;
      },
      labels);
  r.AddCounterFunction(
      "pong_experiment_reruns_total",
      "Trials rerun from their seeds after their server was lost (counted as workers end)",
      [&counters] { return static_cast<double>(counters.reruns.load()); }, labels);
  auto server = pong::metrics::MetricsServer::Start(
      r, {.address = flags.address, .allow_remote = flags.allow_remote});
  if (!server.ok()) return server.status();
  metrics->server_ = std::move(server).value();
  return metrics;
}

}  // namespace bootstrap::cli
