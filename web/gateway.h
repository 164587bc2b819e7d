#pragma once

// Gateway: pong-web's HTTP and WebSocket server (Boost.Beast, one I/O thread). It serves the
// page (web/page_assets.h) at "/", the world list at "/api/worlds", its counters at
// "/api/stats", the followed experiments at "/api/experiments" and the viewers' WebSocket at
// "/ws" (docs/WEB.md). The servers are reached as an
// ordinary client: a WorldDirectory lists their worlds, a FeedHub subscribes to the streams of
// the worlds that viewers watch.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pong/client/client.h"
#include "pong/common/status.h"
#include "web/listen_address.h"

namespace pong::web {

struct GatewayOptions {
  std::vector<std::string> servers;    // request endpoints, one per source
  std::vector<std::string> streams;    // their frame streams, same order and count
  pong::client::ClientOptions client;  // CURVE keys and timeout for both
  // bootstrap-agent --telemetry endpoints: what agents perceive in the watched worlds.
  std::vector<std::string> telemetry;
  // bootstrap-agent experiment --out directories, followed as they grow (docs/WEB.md,
  // "Experiments"); one that does not exist yet is waited for.
  std::vector<std::string> experiments;
  ListenAddress listen{.host = "127.0.0.1", .port = 8080, .loopback = true};
  // TLS (HTTPS and WSS): PEM files of the certificate (chain) and its private key; both
  // empty = plain HTTP.
  std::string tls_cert_file;
  std::string tls_key_file;
  // The access token every request must carry (Authorization: Bearer, the cookie the page
  // gets, or ?token= once); empty = none.
  std::string token;
  // Pages may create real-time worlds and play them (--allow-control); off = watch only, and
  // the control commands are refused.
  bool allow_control = false;
  // Worlds one page may create and play at once.
  size_t max_played_per_viewer = 4;
  // Frames queued for one viewer before the oldest is dropped (>= 1).
  size_t viewer_queue_frames = 8;
  // Frames in flight (sent, not acknowledged) per watched world to a viewer that sends acks
  // (web/viewer_queue.h); 0 = acks are accepted and change nothing.
  size_t ack_window_frames = 2;
  // Worlds one viewer may watch at once (the page's grid).
  size_t max_watched_per_viewer = 16;
  // How often the world list is asked for.
  std::chrono::milliseconds list_interval{500};
};

class Gateway {
 public:
  // Binds `options.listen` and starts serving on a thread of its own. kInvalidArgument when
  // servers and streams differ in count or none is given, or a TLS file cannot be used
  // (naming it); kUnavailable when the address cannot be bound (naming it and why).
  static p2p::Result<std::unique_ptr<Gateway>> Start(GatewayOptions options);
  ~Gateway();  // stops serving and closes every connection
  Gateway(const Gateway&) = delete;
  Gateway& operator=(const Gateway&) = delete;

  uint16_t port() const;  // the bound port (the one chosen when listen.port was 0)

  struct State;

 private:
  explicit Gateway(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace pong::web
