#pragma once

// ConnectionWatch: the server's sockets as their socket monitors (server/socket_monitor.h)
// report them. It counts the connections accepted and closed and the handshakes that failed
// on the request and stream sockets (SocketCounts, read by any thread), notes
// the connection each request came over, reads the request socket's disconnect events into a
// ConnectionTracker (server/connection_tracker.h), and closes the worlds of clients whose
// connections all closed more than the grace period ago.
//
// On a CURVE server it also binds each routing id to the client (key) that first sent a
// request with it, for as long as the client has a connection and for the grace period after
// its last one closed (with no grace: while the server runs): a request from another key with
// a bound routing id is refused (Admit), and the replies still queued for a connection that
// closed are dropped, so that no later connection with its routing id receives them. (The
// CURVE server's request socket has no router handover: ZeroMQ itself refuses a second
// connection with the routing id of a live one.) The transport's thread only, but for the
// counts.

#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "server/connection_tracker.h"
#include "server/reply_queues.h"
#include "server/socket_monitor.h"
#include "server/world_service.h"

namespace zmq {
class context_t;
class socket_t;
}  // namespace zmq

namespace pong::server {

// One socket's connections as its monitor reported them, running totals: written by the
// transport's thread, read by any (the metrics' scrapes).
struct SocketCounts {
  std::atomic<uint64_t> accepted{0};
  std::atomic<uint64_t> closed{0};
  std::array<std::atomic<uint64_t>, kHandshakeFailures> failed{};  // by HandshakeFailure
};

class ConnectionWatch {
 public:
  // Closes the worlds of a client `grace` after its last connection closed (0: never); binds
  // routing ids to keys when `bind_keys` (a CURVE server). `service` and `queues` are borrowed
  // and outlive the watch.
  ConnectionWatch(std::chrono::milliseconds grace, bool bind_keys, WorldService& service,
                  ReplyQueues& queues);
  ~ConnectionWatch();
  ConnectionWatch(const ConnectionWatch&) = delete;
  ConnectionWatch& operator=(const ConnectionWatch&) = delete;

  // Starts watching `router` (on `context`): its failed handshakes, and its closed connections
  // when the grace is > 0 or routing ids are bound. `curve`: whether the socket is a CURVE
  // server. Throws zmq::error_t when the monitor cannot be started.
  void Start(zmq::context_t& context, zmq::socket_t& router, bool curve);
  // Also counts the failed handshakes of the stream socket `xpub`.
  void WatchStream(zmq::context_t& context, zmq::socket_t& xpub, bool curve);
  // Notes the connection a request from `identity` (of `client`) came over; `fd` is its
  // descriptor (< 0: none, inproc).
  void Note(std::string_view identity, int fd, const std::string& client);
  // Whether `client` may send requests with routing id `identity`: it is bound to no other
  // client (then it is bound to this one). Always true without binding.
  bool Admit(std::string_view identity, const std::string& client);
  // Reads the monitors: closed connections into the tracker, failed handshakes into the
  // service's statistics, both into the sockets' counts.
  void ReadMonitor(Clock::time_point now);
  // The connections of the request socket and of the stream socket (none without a stream).
  const SocketCounts& request_counts() const { return request_counts_; }
  const SocketCounts& stream_counts() const { return stream_counts_; }
  // Reads the monitors and closes the worlds of clients whose connections closed more than the
  // grace period before `now`.
  void Reap(Clock::time_point now);

 private:
  // Whether closed connections are tracked: for the grace period or for the bindings.
  bool tracking() const { return grace_.count() > 0 || bind_keys_; }

  WorldService& service_;
  ReplyQueues& queues_;
  std::chrono::milliseconds grace_;
  bool bind_keys_;
  // Routing id -> the Caller::client it is bound to (bind_keys_ only).
  std::unordered_map<std::string, std::string, IdentityHash, std::equal_to<>> bindings_;
  std::unique_ptr<SocketMonitor> monitor_;         // the router's, set by Start
  std::unique_ptr<SocketMonitor> stream_monitor_;  // the stream socket's; null: no stream
  SocketEvents events_;         // reused: what the request socket's monitor reported
  SocketEvents stream_events_;  // reused: the stream socket's
  SocketCounts request_counts_;
  SocketCounts stream_counts_;
  ConnectionTracker tracker_;
  // The connection the tracker last noted (routing id and descriptor; -1: none since the
  // monitor last reported a closed connection): a request over it has nothing to tell.
  std::string noted_identity_;
  int noted_fd_ = -1;
};

}  // namespace pong::server
