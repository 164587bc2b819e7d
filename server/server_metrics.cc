#include "server/server_metrics.h"

#include <algorithm>
#include <chrono>
#include <string>

#include "server/connection_watch.h"

namespace pong::server {
namespace {

double Load(const std::atomic<uint64_t>& value) {
  return static_cast<double>(value.load(std::memory_order_relaxed));
}

// The request metrics by type and code, their handling times and the threads' CPU time.
void RegisterRequestMetrics(metrics::Registry& registry, const RequestMetrics& requests) {
  for (int t = 0; t < kRequestTypes; ++t) {
    const auto type = static_cast<RequestType>(t);
    registry.AddCounterFunction(
        "pong_server_requests_started_total", "Requests the server began to handle, by type",
        [&requests, type] { return static_cast<double>(requests.started(type)); },
        {{"type", std::string(Name(type))}});
  }
  for (int t = 0; t < kRequestTypes; ++t) {
    const auto type = static_cast<RequestType>(t);
    for (int code = 0; code < kErrorCodes; ++code) {
      registry.AddCounterFunction(
          "pong_server_requests_handled_total",
          "Requests answered, by type and the reply's error code (OK: none)",
          [&requests, type, code] { return static_cast<double>(requests.handled(type, code)); },
          {{"type", std::string(Name(type))}, {"code", std::string(ErrorCodeLabel(code))}});
    }
  }
  for (int t = 0; t < kRequestTypes; ++t) {
    const auto type = static_cast<RequestType>(t);
    registry.AddHistogramFunction(
        "pong_server_request_handling_seconds",
        "Seconds from a request's arrival to its reply, by type (requests refused unexecuted "
        "are not timed)",
        HandlingBounds(),
        [&requests, type] {
          const HandlingTimes times = requests.handling(type);
          return metrics::HistogramValue{times.cumulative, times.sum_seconds};
        },
        {{"type", std::string(Name(type))}});
  }
  for (int thread = 0; thread < requests.threads(); ++thread) {
    registry.AddCounterFunction(
        "pong_server_thread_cpu_seconds_total",
        "CPU seconds of each serving thread (0: the transport's, which serves shard 0 and the "
        "requests on no world; i: shard i's)",
        [&requests, thread] { return std::max(requests.cpu_seconds(thread), 0.0); },
        {{"thread", std::to_string(thread)}});
  }
}

// The connections of one socket (`socket`: "request" or "stream").
void RegisterHandshakeFailures(metrics::Registry& registry, const SocketCounts& counts,
                               const std::string& socket) {
  for (int kind = 0; kind < kHandshakeFailures; ++kind) {
    registry.AddCounterFunction(
        "pong_server_handshake_failures_total",
        "Connections refused or lost in their ZMTP handshake, by socket and reason (auth: a "
        "client key not authorized; server_key: a client with another server public key; "
        "mechanism: plain against CURVE or the reverse; protocol: not ZMTP; lost: closed "
        "during the handshake)",
        [&counts, kind] { return Load(counts.failed[static_cast<size_t>(kind)]); },
        {{"socket", socket}, {"reason", std::string(Name(static_cast<HandshakeFailure>(kind)))}});
  }
}

}  // namespace

void RegisterServerMetrics(metrics::Registry& registry, const Server& server) {
  const WorldService& service = server.service();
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
  if (const RequestMetrics* requests = service.request_metrics(); requests != nullptr) {
    RegisterRequestMetrics(registry, *requests);
  }
  total("pong_world_steps_total", "World steps taken", &ServiceStats::steps);
  registry.AddGaugeFunction("pong_worlds_active", "Worlds open", [&service] {
    const ServiceStats st = service.stats();
    const double gone = static_cast<double>(st.worlds_reaped + st.worlds_closed);
    return std::max(static_cast<double>(st.worlds_created) - gone, 0.0);
  });
  total("pong_worlds_created_total", "Worlds created", &ServiceStats::worlds_created);
  total("pong_worlds_closed_total", "Worlds closed by CloseWorld", &ServiceStats::worlds_closed);
  total("pong_worlds_reaped_total", "Worlds closed by the idle timeout or a disconnect",
        &ServiceStats::worlds_reaped);
  total("pong_stream_frames_published_total",
        "Frames published on the stream (of worlds someone watched)",
        &ServiceStats::frames_published);
  const SocketCounts& connections = server.request_connections();
  const SocketCounts& stream = server.stream_connections();
  registry.AddGaugeFunction(
      "pong_server_connections", "Connections open on the request socket", [&connections] {
        return std::max(Load(connections.accepted) - Load(connections.closed), 0.0);
      });
  registry.AddCounterFunction("pong_server_disconnects_total",
                              "Connections of the request socket that closed",
                              [&connections] { return Load(connections.closed); });
  registry.AddGaugeFunction(
      "pong_stream_spectators", "Connections open on the frame stream socket",
      [&stream] { return std::max(Load(stream.accepted) - Load(stream.closed), 0.0); });
  RegisterHandshakeFailures(registry, connections, "request");
  RegisterHandshakeFailures(registry, stream, "stream");
  registry.AddGaugeFunction("pong_server_queued_reply_bytes",
                            "Bytes of replies held unread for all clients",
                            [&server] { return static_cast<double>(server.queued_reply_bytes()); });
  registry.AddGaugeFunction(
      "pong_server_queued_reply_bytes_limit",
      "The most bytes of replies held unread for all clients (--max-total-queued-bytes)",
      [&service] { return static_cast<double>(service.options().max_total_queued_bytes); });
  total("pong_server_quota_refusals_total",
        "Requests refused over max_pipelined_requests or the queued reply bytes",
        &ServiceStats::pipelining_rejected);
  total("pong_server_permission_denied_total", "Requests that named another client's world",
        &ServiceStats::permission_denied);
}

}  // namespace pong::server
