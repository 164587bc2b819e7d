#pragma once

// ConnectionWatch: the request socket's connections as the socket monitor reports them. It
// notes the connection each request came over, reads the monitor's disconnect events into a
// ConnectionTracker (server/connection_tracker.h), and closes the worlds of clients whose
// connections all closed more than the grace period ago. The transport's thread only.

#include <chrono>
#include <memory>
#include <string>
#include <string_view>

#include "server/connection_tracker.h"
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

  // Starts watching `router` (on `context`) when the grace is > 0; otherwise watches nothing.
  // Throws zmq::error_t when the monitor cannot be started.
  void Start(zmq::context_t& context, zmq::socket_t& router);
  bool watching() const { return monitor_ != nullptr; }
  // Notes the connection a request from `identity` (of `client`) came over; `fd` is its
  // descriptor (< 0: none, inproc).
  void Note(std::string_view identity, int fd, const std::string& client);
  // Reads the monitor and closes the worlds of clients whose connections closed more than the
  // grace period before `now`.
  void Reap(Clock::time_point now);

 private:
  // Reads the monitor's disconnect events into the tracker.
  void ReadMonitor(Clock::time_point now);

  WorldService& service_;
  std::chrono::milliseconds grace_;
  std::unique_ptr<zmq::socket_t> monitor_;  // the router's disconnect events; null: not watched
  ConnectionTracker tracker_;
  // The connection the tracker last noted (routing id and descriptor; -1: none since the
  // monitor last reported a closed connection): a request over it has nothing to tell.
  std::string noted_identity_;
  int noted_fd_ = -1;
};

}  // namespace pong::server
