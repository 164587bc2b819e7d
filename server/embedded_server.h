#pragma once

// EmbeddedServer: a pong-server running on a thread of this process, serving requests on an
// inproc:// endpoint of a client Context (no frame stream). Clients connect to endpoint() with
// that Context in ClientOptions::context; inproc:// needs no port and no second process, which
// is how bootstrap-agent runs when it is given no --server. Its worlds are never reaped for
// idleness: the clients of this process own them.
//
// Move-only. The server serves any number of clients, from any threads, until it is destroyed.

#include <memory>
#include <string>

#include "client/context.h"
#include "common/status.h"

namespace pong::server {

struct EmbeddedServerOptions {
  // The server name its handshake replies and log lines carry.
  std::string name = "pong-server (embedded)";
};

class EmbeddedServer {
 public:
  // Binds a fresh endpoint inproc://pong-embedded-<n> in `context` (n counts the embedded
  // servers of this process) and starts serving on a new thread. kUnavailable when the bind
  // fails.
  static p2p::Result<EmbeddedServer> Start(client::Context context,
                                           EmbeddedServerOptions options = {});
  EmbeddedServer(EmbeddedServer&&) noexcept;
  EmbeddedServer& operator=(EmbeddedServer&&) noexcept;
  // Stops serving (within 100 ms) and joins the thread. Replies not yet sent are dropped.
  ~EmbeddedServer();

  // The inproc:// endpoint, reachable only from `context()`.
  const std::string& endpoint() const;
  const client::Context& context() const;

 private:
  struct Impl;
  explicit EmbeddedServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::server
