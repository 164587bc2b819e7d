#pragma once

// Server: the ZeroMQ transport around a WorldService. A ROUTER socket takes requests from
// DEALER or REQ clients (one frame per request; a REQ delimiter is echoed back), an XPUB
// socket streams frames to subscribers (one topic per world, "world/<id>/"; frames are built
// only for worlds someone subscribed to). One thread runs the loop; the embedded server of
// bootstrap-agent runs it on a background thread over inproc:// endpoints.
//
// With a CURVE secret key both sockets are CURVE servers (RFC 26): connections are encrypted
// and a ZAP handler (server/zap_handler.h) admits only the authorized client keys; each
// request's caller is then its key, so a client owns its worlds across connections. Without
// CURVE the caller is the connection, and only local endpoints (server/local_endpoint.h) may
// be bound unless `insecure` is set.

#include <atomic>
#include <memory>
#include <set>
#include <string>

#include "common/status.h"
#include "server/world_service.h"

namespace zmq {
class context_t;
}

namespace pong::server {

struct ServerOptions {
  // Request socket (ROUTER). "tcp://127.0.0.1:*" picks a free port; see endpoint().
  std::string bind = "tcp://127.0.0.1:5555";
  // Frame stream (XPUB). Empty = no stream socket.
  std::string stream = "tcp://127.0.0.1:5556";
  // The server's CURVE secret key (Z85). Empty = plain connections (no encryption, no
  // authentication).
  std::string curve_secret_key;
  // Public keys (Z85) of the clients admitted; required, non-empty, with a secret key.
  std::set<std::string> authorized_keys;
  // Of those, the keys that may list every client's worlds (ListWorlds.all_clients). On a
  // plain server every client may.
  std::set<std::string> operator_keys;
  // Serve plain connections on endpoints reachable from the network. Off: such a bind fails.
  bool insecure = false;
  ServiceOptions service;
};

class Server {
 public:
  // Binds both sockets on `context` (borrowed; must outlive the server). kUnavailable with the
  // endpoint and the reason when a bind fails (e.g. the port is taken); kFailedPrecondition
  // for a plain non-local endpoint without `insecure`; kInvalidArgument for a bad key.
  static p2p::Result<std::unique_ptr<Server>> Create(zmq::context_t& context,
                                                     const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Serves until `stop` becomes true (checked at least every 100 ms). Never throws.
  void Run(const std::atomic<bool>& stop);

  // The endpoints actually bound (wildcard ports resolved).
  const std::string& endpoint() const;
  const std::string& stream_endpoint() const;
  const WorldService& service() const;

 private:
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::server
