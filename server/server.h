#pragma once

// Server: the ZeroMQ transport around a WorldService. A ROUTER socket takes requests from
// DEALER or REQ clients (one frame per request; a REQ delimiter is echoed back), an XPUB
// socket streams frames to subscribers (one topic per world, "world/<id>/"; frames are built
// only for worlds someone subscribed to). The thread that calls Run owns both sockets; the
// embedded server of bootstrap-agent runs it on a background thread over inproc:// endpoints.
//
// With `threads` N > 1 the worlds are split into N shards (ServiceOptions::shards): Run's
// thread serves shard 0 and every request on no world, and N - 1 shard threads serve one
// shard each, so a world is always stepped by the same thread. A request on one shard runs on
// that shard's thread; a Batch over several runs on each of their threads at once and is
// answered whole. Each connection's replies leave in request order: a request on no world
// (Handshake, CreateWorld, ListWorlds) waits until the connection's earlier requests are
// done, so it sees their effects, and the requests after it wait for it. A world's replies
// are the same byte for byte whatever N. Real-time worlds tick on their shard's thread;
// frames are published from there (the XPUB socket is shared behind a lock).
//
// ZMTP heartbeats ping every connection; a connection that dies (its process killed, its
// network lost) is closed by ZeroMQ, and the worlds of a client whose connections are all
// closed are closed `disconnect_grace` later (server/connection_tracker.h), unless it
// reconnects first with the same routing id (router_handover) or CURVE key.
//
// With a CURVE secret key both sockets are CURVE servers (RFC 26): connections are encrypted
// and a ZAP handler (server/zap_handler.h) admits only the authorized client keys; each
// request's caller is then its key, so a client owns its worlds across connections. Without
// CURVE the caller is the connection, and only local endpoints (server/local_endpoint.h) may
// be bound unless `insecure` is set.

#include <atomic>
#include <chrono>
#include <memory>
#include <set>
#include <string>

#include "pong/common/status.h"
#include "server/world_service.h"

namespace zmq {
class context_t;
}

namespace pong::server {

struct SocketCounts;  // server/connection_watch.h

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
  // Threads serving requests, 1..kMaxShards (see above); also ServiceOptions::shards.
  uint32_t threads = 1;
  // ZMTP heartbeats on the request socket: a ping to every connection this often, and a
  // connection silent for heartbeat_timeout is closed (0 = no heartbeats). The pings ask
  // clients to drop a connection that stays silent as long (ZMQ_HEARTBEAT_TTL).
  std::chrono::milliseconds heartbeat_interval{1000};
  std::chrono::milliseconds heartbeat_timeout{5000};
  // The worlds of a client whose connections are all closed are closed this long after the
  // last one closed (0 = never; only the idle timeout closes them).
  std::chrono::milliseconds disconnect_grace{5000};
  // Busy-poll (0 = off): each wait for a request first spins this long on non-blocking
  // receives before it blocks, which costs a core meanwhile (docs/PERFORMANCE.md, "Busy-poll").
  std::chrono::microseconds busy_poll{0};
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
  // The connections of the request socket and of the stream socket as their monitors report
  // them (server/connection_watch.h). Any thread.
  const SocketCounts& request_connections() const;
  const SocketCounts& stream_connections() const;
  // Bytes of replies held unread for all clients (ReplyQueues::total_bytes), as the serving
  // loop last sampled them (at least every 100 ms while it runs). Any thread.
  uint64_t queued_reply_bytes() const;

 private:
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::server
