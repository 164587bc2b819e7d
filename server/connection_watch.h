#pragma once

// ConnectionWatch: the server's sockets as their socket monitors (server/socket_monitor.h)
// report them. It counts the handshakes that failed on the request and stream sockets, notes
// the connection each request came over, reads the request socket's disconnect events into a
// ConnectionTracker (server/connection_tracker.h), and closes the worlds of clients whose
// connections all closed more than the grace period ago. The transport's thread only.

#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "server/connection_tracker.h"
#include "server/socket_monitor.h"
#include "server/world_service.h"

namespace zmq {
class context_t;
class socket_t;
}  // namespace zmq

namespace pong::server {

class ConnectionWatch {
 public:
  // Closes the worlds of a client `grace` after its last connection closed (0: never).
  // `service` is borrowed and outlives the watch.
  ConnectionWatch(std::chrono::milliseconds grace, WorldService& service);
  ~ConnectionWatch();
  ConnectionWatch(const ConnectionWatch&) = delete;
  ConnectionWatch& operator=(const ConnectionWatch&) = delete;

  // Starts watching `router` (on `context`): its failed handshakes, and its closed connections
  // when the grace is > 0. `curve`: whether the socket is a CURVE server. Throws zmq::error_t
  // when the monitor cannot be started.
  void Start(zmq::context_t& context, zmq::socket_t& router, bool curve);
  // Also counts the failed handshakes of the stream socket `xpub`.
  void WatchStream(zmq::context_t& context, zmq::socket_t& xpub, bool curve);
  // Notes the connection a request from `identity` (of `client`) came over; `fd` is its
  // descriptor (< 0: none, inproc).
  void Note(std::string_view identity, int fd, const std::string& client);
  // Reads the monitors (counting failed handshakes in the service's statistics) and closes the
  // worlds of clients whose connections closed more than the grace period before `now`.
  void Reap(Clock::time_point now);

 private:
  // Reads the monitors: closed connections into the tracker, failed handshakes into the
  // statistics.
  void ReadMonitor(Clock::time_point now);
  bool tracking() const { return grace_.count() > 0; }

  WorldService& service_;
  std::chrono::milliseconds grace_;
  std::unique_ptr<SocketMonitor> monitor_;         // the router's, set by Start
  std::unique_ptr<SocketMonitor> stream_monitor_;  // the stream socket's; null: no stream
  std::vector<int> closed_fds_;  // reused: the connections the monitor reported closed
  ConnectionTracker tracker_;
  // The connection the tracker last noted (routing id and descriptor; -1: none since the
  // monitor last reported a closed connection): a request over it has nothing to tell.
  std::string noted_identity_;
  int noted_fd_ = -1;
};

}  // namespace pong::server
