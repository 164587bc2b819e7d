#pragma once

// EmbeddedServer: a pong-server inside this process, for the clients of one client Context
// (no frame stream), which is how bootstrap-agent runs when it is given no --server. Clients
// connect to endpoint(), an inproc:// name, with that Context in ClientOptions::context.
// By default the server is offered in the Context (client/embedding/in_process_service.h): each
// client call runs the server's protocol code (WorldService, the same replies, errors and limits as
// pong-server) on the calling thread, with no socket, no hop to a server thread and no copy
// of the reply; clients on different threads each step their worlds at once, a client's worlds
// being in one shard of their own (ServiceOptions::place_by_client; a shard a core).
// EmbeddedTransport::kSocket instead binds a ROUTER socket at the endpoint, served by a thread of
// its own as a separate pong-server would be, to compare the two. Its worlds are never reaped for
// idleness: the clients of this process own them. Each client connection is its own caller (it owns
// the worlds it creates, within the per-client quotas).
//
// Move-only. The server serves any number of clients, from any threads, until it is destroyed.

#include <memory>
#include <string>

#include "pong/client/context.h"
#include "pong/common/status.h"

namespace pong::server {

// How an embedded server's clients reach it.
enum class EmbeddedTransport {
  kInProcess,  // direct calls on the client's thread: a shard per core, a client's worlds in one
  kSocket,     // a ZeroMQ ROUTER socket on inproc://, served by the server's own thread
};

struct EmbeddedServerOptions {
  // The server name its handshake replies and log lines carry.
  std::string name = "pong-server (embedded)";
  EmbeddedTransport transport = EmbeddedTransport::kInProcess;
  // Serve GetGroundTruth, as pong-server --ground-truth (experiment iteration's reference arm).
  bool ground_truth = false;
};

class EmbeddedServer {
 public:
  // Takes a fresh endpoint inproc://pong-embedded-<n> in `context` (n counts the embedded
  // servers of this process) and offers the server there, or binds it and starts serving on
  // a new thread (kSocket). kUnavailable when the bind fails.
  static p2p::Result<EmbeddedServer> Start(client::Context context,
                                           EmbeddedServerOptions options = {});
  EmbeddedServer(EmbeddedServer&&) noexcept;
  EmbeddedServer& operator=(EmbeddedServer&&) noexcept;
  // Stops serving: clients' later calls fail with kUnavailable (kSocket: after their timeout;
  // the thread stops within 100 ms and replies not yet sent are dropped).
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
