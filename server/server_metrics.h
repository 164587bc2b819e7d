#pragma once

// pong-server --metrics: the server's statistics (WorldService::stats(), running totals kept
// in atomics) as Prometheus metrics, read at each scrape on the metrics server's own thread:
// the request path neither takes a lock for them nor waits on a scrape. docs/METRICS.md lists
// each metric.

#include "metrics/registry.h"
#include "server/world_service.h"

namespace pong::server {

// Registers the metrics of `service` (borrowed; it must outlive `registry`'s scrapes).
void RegisterServerMetrics(metrics::Registry& registry, const WorldService& service);

}  // namespace pong::server
