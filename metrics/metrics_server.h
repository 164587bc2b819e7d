#pragma once

// MetricsServer: serves a Registry's /metrics over HTTP/1.1 (Boost.Beast) on a thread of its
// own, so a scrape never runs on, or waits for, the code it measures. GET and HEAD of
// /metrics answer 200 with the text format 0.0.4; another path gets 404, another method 405,
// a request whose header exceeds the limit 431, one that does not parse 400 (each then
// closed); a client silent for the read timeout, or one connection over the limit, is
// closed. Loopback only unless allow_remote (the rule of pong-server's request socket).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "metrics/registry.h"
#include "pong/common/status.h"

namespace pong::metrics {

struct MetricsServerOptions {
  // HOST:PORT to listen on, e.g. 127.0.0.1:9464; port 0 takes a free one (see port()).
  std::string address = "127.0.0.1:9464";
  bool allow_remote = false;                // a non-loopback HOST needs it
  int max_connections = 16;                 // more at once are closed on accept
  std::chrono::milliseconds timeout{5000};  // to read a request and to write its response
  size_t max_header_bytes = 8192;
};

class MetricsServer {
 public:
  // Listens and starts serving `registry` (borrowed; it must outlive the server).
  // kInvalidArgument for an address that does not parse or is not loopback without
  // allow_remote, kUnavailable when it cannot be bound.
  static p2p::Result<std::unique_ptr<MetricsServer>> Start(const Registry& registry,
                                                           const MetricsServerOptions& options);
  ~MetricsServer();  // stops serving and joins the thread
  MetricsServer(const MetricsServer&) = delete;
  MetricsServer& operator=(const MetricsServer&) = delete;

  uint16_t port() const;
  // http://HOST:PORT/metrics
  std::string url() const;

 private:
  struct Impl;
  explicit MetricsServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::metrics
