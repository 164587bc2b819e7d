#pragma once

// pong-server --metrics: the server's state as Prometheus metrics, read at each scrape on the
// metrics server's own thread from atomics the serving code keeps: the service's running
// totals (WorldService::stats()) and request metrics (server/request_metrics.h, on with
// ServiceOptions::metrics), the sockets' connections (server/connection_watch.h) and the
// queued reply bytes the serving loop samples. The request path neither takes a lock for them
// nor waits on a scrape. docs/METRICS.md lists each metric.

#include "metrics/registry.h"
#include "server/server.h"

namespace pong::server {

// Registers the metrics of `server` (borrowed; it must outlive `registry`'s scrapes).
void RegisterServerMetrics(metrics::Registry& registry, const Server& server);

}  // namespace pong::server
