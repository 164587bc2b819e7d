#include "server/server_metrics.h"

#include <chrono>
#include <string>

namespace pong::server {

void RegisterServerMetrics(metrics::Registry& registry, const WorldService& service) {
  const auto total = [&registry, &service](const std::string& name, const std::string& help,
                                           uint64_t ServiceStats::*field) {
    registry.AddCounterFunction(
        name, help, [&service, field] { return static_cast<double>(service.stats().*field); });
  };
  registry.AddGaugeFunction("pong_build_info", "Build information: always 1", [] { return 1.0; },
                            {{"program", "pong-server"}, {"version", P2P_VERSION}});
  const double start =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  registry.AddGaugeFunction("pong_server_start_time_seconds",
                            "When the server started, seconds since the Unix epoch",
                            [start] { return start; });
  total("pong_server_requests_total", "Requests handled", &ServiceStats::requests);
  total("pong_server_error_replies_total", "Error replies sent", &ServiceStats::errors);
  total("pong_server_dropped_messages_total",
        "Messages dropped with no reply possible (bad envelopes)", &ServiceStats::dropped);
  total("pong_world_steps_total", "World steps taken", &ServiceStats::steps);
  total("pong_worlds_created_total", "Worlds created", &ServiceStats::worlds_created);
  total("pong_worlds_reaped_total", "Worlds closed by the idle timeout or a disconnect",
        &ServiceStats::worlds_reaped);
  total("pong_server_quota_refusals_total",
        "Requests refused over max_pipelined_requests or the queued reply bytes",
        &ServiceStats::pipelining_rejected);
  total("pong_server_permission_denied_total", "Requests that named another client's world",
        &ServiceStats::permission_denied);
}

}  // namespace pong::server
