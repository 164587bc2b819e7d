// pong-server: hosts Pong worlds over ZeroMQ (pong.v1). See README.md and proto/.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>
#include <zmq.hpp>

#include "metrics/json_log.h"
#include "metrics/metrics_server.h"
#include "metrics/registry.h"
#include "pong/keys/curve_key.h"
#include "server/ready_file.h"
#include "server/server.h"
#include "server/server_metrics.h"

namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnSignal(int /*signal*/) { g_stop.store(true); }

// The bound endpoints as the ready file's JSON, for whoever started us (and the metrics URL
// when --metrics is on).
std::string ReadyJson(const pong::server::Server& server, const std::string& metrics_url) {
  nlohmann::json ready = {{"endpoint", server.endpoint()},
                          {"stream_endpoint", server.stream_endpoint()},
                          {"pid", static_cast<long>(getpid())}};
  if (!metrics_url.empty()) ready["metrics"] = metrics_url;
  return ready.dump() + "\n";
}

}  // namespace

int main(int argc, char** argv) try {
  pong::server::ServerOptions options;
  std::string ready_file;
  std::string log_level = "info";
  std::string log_format = "text";
  pong::metrics::MetricsServerOptions metrics_options{.address = ""};
  double idle_seconds = 600;
  double heartbeat_seconds = 1;
  double heartbeat_timeout_seconds = 5;
  double disconnect_grace_seconds = 5;
  int busy_poll_us = 0;
  // One core is left to ZeroMQ's I/O thread, which carries every request and reply: on 2 cores
  // a second shard thread halved a K = 64 batch's rate over tcp (docs/PERFORMANCE.md).
  options.threads =
      std::clamp(std::thread::hardware_concurrency(), 2u, pong::server::kMaxShards + 1) - 1;
  std::string curve_secret_key_file;
  std::string authorized_keys_path;
  std::string operator_keys_path;

  CLI::App app{
      "pong-server: hosts pixel-level Pong worlds for many clients over ZeroMQ "
      "(protocol pong.v1, see proto/pong/v1/pong.proto)"};
  app.add_option("--bind", options.bind,
                 "Request endpoint (ROUTER). tcp://127.0.0.1:* picks a free port")
      ->capture_default_str();
  app.add_option("--stream", options.stream,
                 "Frame stream endpoint (PUB, topic world/<id>/); empty string disables it")
      ->capture_default_str();
  auto* curve_key =
      app.add_option("--curve-secret-key", curve_secret_key_file,
                     "CURVE: encrypt and authenticate both sockets with this secret key file "
                     "(PREFIX.key of pong-keygen; clients take PREFIX.pub as "
                     "--server-public-key). See docs/SECURITY.md");
  auto* authorized =
      app.add_option("--authorized-keys", authorized_keys_path,
                     "CURVE: the clients admitted, a file of Z85 public keys (one per line, # "
                     "comments) or a directory of *.pub files; each key owns its worlds");
  curve_key->needs(authorized);
  authorized->needs(curve_key);
  app.add_option("--operator-keys", operator_keys_path,
                 "CURVE: keys (file or directory, as --authorized-keys) that may list every "
                 "client's worlds (ListWorlds.all_clients); on a plain server anyone may")
      ->needs(curve_key);
  app.add_flag("--insecure", options.insecure,
               "Serve plain (unencrypted, unauthenticated) connections on a non-loopback "
               "--bind/--stream; without CURVE such a bind is refused");
  app.add_option("--ready-file", ready_file,
                 "Once listening, write {\"endpoint\", \"stream_endpoint\", \"pid\"} as JSON "
                 "to this file (for scripts and tests using wildcard ports)");
  app.add_flag("--ground-truth", options.service.ground_truth,
               "Serve GetGroundTruth (object positions, true background): for tests and tools; "
               "agents never use it");
  app.add_option("--idle-timeout", idle_seconds,
                 "Close worlds no request touched for this many seconds (0 = never)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e7));
  app.add_option(
         "--threads", options.threads,
         "Threads serving requests; the worlds are split among them and a world is "
         "always stepped by the same one (default: the machine's cores less one, at least 1)")
      ->capture_default_str()
      ->envname("PONG_SERVER_THREADS")
      ->check(CLI::Range(1u, pong::server::kMaxShards));
  app.add_option("--heartbeat-interval", heartbeat_seconds,
                 "Seconds between ZMTP heartbeat pings to each connection (0 = none); the pings "
                 "also ask clients to drop a server silent for --heartbeat-timeout")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--heartbeat-timeout", heartbeat_timeout_seconds,
                 "A connection that answers no ping for this many seconds is closed as dead")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  app.add_option("--disconnect-grace", disconnect_grace_seconds,
                 "Close a client's worlds this many seconds after its last connection closed "
                 "(process killed, network lost); a client that reconnects first (same routing "
                 "id or CURVE key) keeps them. 0 = never (only --idle-timeout)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e7));
  app.add_option("--busy-poll-us", busy_poll_us,
                 "Spin this many microseconds on non-blocking receives before each blocking "
                 "wait for a request (0 = block at once); costs a core while it spins "
                 "(docs/PERFORMANCE.md, \"Busy-poll\")")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  app.add_option("--max-worlds", options.service.max_worlds, "Most worlds open at once")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1u << 20));
  app.add_option("--max-message-bytes", options.service.max_message_bytes,
                 "Largest request accepted; larger ones get a TOO_LARGE error")
      ->capture_default_str()
      ->check(CLI::Range(1u << 10, 1u << 26));
  app.add_option("--max-pipelined-requests", options.service.max_pipelined_requests,
                 "Replies queued for a client that does not read them; further requests get "
                 "RESOURCE_EXHAUSTED unexecuted (HandshakeReply.max_pipelined_requests)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1u << 20));
  app.add_option("--max-queued-bytes", options.service.max_queued_bytes,
                 "Bytes of replies held unread for one client (in the server's queue and in "
                 "ZeroMQ's), and of frames queued for one stream subscriber")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t{1} << 16, uint64_t{1} << 36));
  app.add_option("--max-total-queued-bytes", options.service.max_total_queued_bytes,
                 "Bytes of replies held unread for all clients together; beyond it requests get "
                 "RESOURCE_EXHAUSTED unexecuted (HandshakeReply.max_total_queued_bytes)")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t{1} << 16, uint64_t{1} << 40));
  app.add_option("--max-frame-pixels", options.service.max_frame_pixels,
                 "Largest world frame (width x height) CreateWorld accepts")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t{1600}, uint64_t{4096} * 4096));
  app.add_option("--max-world-memory", options.service.max_world_memory_bytes,
                 "Bytes all open worlds may hold together (frames and queued observations); "
                 "CreateWorld beyond it gets RESOURCE_EXHAUSTED")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t{1} << 16, uint64_t{1} << 40));
  app.add_option("--max-batch-items", options.service.max_batch_items,
                 "Most items (resets and steps) one Batch request may carry; a longer batch is "
                 "refused whole with INVALID_ARGUMENT (HandshakeReply.max_batch_items)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1u << 16));
  app.add_option("--max-client-worlds", options.service.max_client_worlds,
                 "Worlds one client (CURVE key, or connection) may have open at once")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1u << 20));
  app.add_option("--max-client-world-memory", options.service.max_client_world_memory_bytes,
                 "Bytes one client's worlds may hold together (as --max-world-memory)")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t{1} << 16, uint64_t{1} << 40));
  app.add_option("--name", options.service.server_name, "Server name sent in the handshake")
      ->capture_default_str();
  app.add_option("--metrics", metrics_options.address,
                 "Serve Prometheus metrics at http://HOST:PORT/metrics, e.g. 127.0.0.1:9464 "
                 "(port 0 = a free one, in the ready file); off by default");
  app.add_flag("--metrics-allow-remote", metrics_options.allow_remote,
               "--metrics: allow a non-loopback HOST");
  app.add_option("--log-format", log_format, "Log lines as text or one JSON object per line")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  CLI11_PARSE(app, argc, argv);

  spdlog::set_level(spdlog::level::from_str(log_level));
  (void)pong::metrics::SetLogFormat(log_format);  // the flag's check admits valid names only
  const auto milliseconds = [](double seconds) {
    return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
  };
  options.service.idle_timeout = milliseconds(idle_seconds);
  options.heartbeat_interval = milliseconds(heartbeat_seconds);
  options.heartbeat_timeout = milliseconds(heartbeat_timeout_seconds);
  options.disconnect_grace = milliseconds(disconnect_grace_seconds);
  options.busy_poll = std::chrono::microseconds(busy_poll_us);

  if (!curve_secret_key_file.empty()) {
    auto secret = pong::keys::ReadSecretKeyFile(curve_secret_key_file, "--curve-secret-key");
    auto authorized_keys = pong::keys::ReadAuthorizedKeys(authorized_keys_path);
    for (const p2p::Status& s : {secret.status(), authorized_keys.status()}) {
      if (!s.ok()) {
        spdlog::error("{}", s.message());
        return 1;
      }
    }
    options.curve_secret_key = *secret;
    options.authorized_keys = std::move(authorized_keys).value();
    if (!operator_keys_path.empty()) {
      auto operators = pong::keys::ReadAuthorizedKeys(operator_keys_path);
      if (!operators.ok()) {
        spdlog::error("--operator-keys: {}", operators.status().message());
        return 1;
      }
      options.operator_keys = std::move(operators).value();
    }
    auto public_key = pong::keys::PublicKeyOf(options.curve_secret_key);
    if (!public_key.ok()) {
      spdlog::error("--curve-secret-key '{}': {}", curve_secret_key_file,
                    public_key.status().message());
      return 1;
    }
    spdlog::info("CURVE on: server public key {}, {} client keys authorized", *public_key,
                 options.authorized_keys.size());
  }

  // The request path counts what the metrics report only when they are served.
  options.service.metrics = !metrics_options.address.empty();

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  zmq::context_t context(1);
  auto server = pong::server::Server::Create(context, options);
  if (!server.ok()) {
    spdlog::error("{}", server.status().message());
    return 1;
  }
  pong::metrics::Registry registry;
  std::unique_ptr<pong::metrics::MetricsServer> metrics;
  if (!metrics_options.address.empty()) {
    pong::server::RegisterServerMetrics(registry, **server);
    auto started = pong::metrics::MetricsServer::Start(registry, metrics_options);
    if (!started.ok()) {
      spdlog::error("--metrics: {}", started.status().message());
      return 1;
    }
    metrics = std::move(started).value();
    spdlog::info("metrics at {}", metrics->url());
  }
  if (!ready_file.empty() && !pong::server::WriteReadyFile(
                                 ready_file, ReadyJson(**server, metrics ? metrics->url() : ""))) {
    spdlog::error(
        "cannot write the ready file '{}'; check the directory exists and is "
        "writable",
        ready_file);
    return 1;
  }
  (*server)->Run(g_stop);
  return 0;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-server: %s\n", e.what());
  return 1;
}
