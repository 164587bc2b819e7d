#pragma once

// ConnectionTracker: which clients still have a live connection, so that the worlds of a
// client whose connections are all gone (its process killed, its network lost) are closed
// within seconds instead of after the idle timeout. No sockets: the transport feeds it.
//
// ZeroMQ tells the application of a closed connection only through the socket monitor, which
// names the connection's file descriptor (ZMQ_EVENT_DISCONNECTED), and of a message's
// connection only through that descriptor (ZMQ_SRCFD); ZMQ_ROUTER_NOTIFY would name the
// routing id but is a draft option that Debian's libzmq 4.3.4 does not build, and it announces
// both events as empty messages, which the protocol answers as requests. So the tracker maps
// descriptors to routing ids as messages arrive, and a routing id to its client (a CURVE key
// may have several connections). A descriptor the kernel reuses is recognized: the new
// connection's first message rebinds it, and a disconnect of a descriptor that is no longer a
// routing id's current one is ignored, as is one the transport reads before the new
// connection's messages (it drains monitor events before rebinding a descriptor).
//
// A client is orphaned when its last connection closes; it is expired `grace` later unless a
// message reaches the server from it first (a Lazy Pirate client reconnecting with the same
// routing id, router_handover, or the same CURVE key): then it keeps its worlds. Not
// thread-safe: the transport's thread drives it.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace pong::server {

class ConnectionTracker {
 public:
  using Clock = std::chrono::steady_clock;

  explicit ConnectionTracker(std::chrono::milliseconds grace) : grace_(grace) {}

  // Whether a message from `routing_id` over descriptor `fd` would rebind a descriptor (a new
  // connection, or a descriptor that names another routing id): the transport then reads the
  // pending disconnect events first.
  bool Rebinds(std::string_view routing_id, int fd) const;
  // A message arrived from `routing_id` (of client `client`) over the connection with
  // descriptor `fd` (>= 0).
  void OnMessage(std::string_view routing_id, int fd, std::string_view client);
  // The connection with descriptor `fd` closed at `now`. Returns the routing id whose current
  // connection it was (nullopt: none, or an older connection of the routing id).
  std::optional<std::string> OnDisconnected(int fd, Clock::time_point now);
  // The clients orphaned for at least the grace period at `now`, each returned once.
  std::vector<std::string> TakeExpired(Clock::time_point now);

  // Connections and clients known (for tests and the log).
  size_t connections() const { return peers_.size(); }
  size_t orphaned_clients() const;

 private:
  struct Peer {
    int fd;
    std::string client;
  };
  struct ClientState {
    int connections = 0;
    Clock::time_point orphaned_since{};  // meaningful when connections == 0
  };
  // Forgets the connection of `routing_id`, orphaning its client when it was the last one.
  void Drop(std::unordered_map<std::string, Peer>::iterator peer, Clock::time_point now);

  std::chrono::milliseconds grace_;
  std::unordered_map<std::string, Peer> peers_;  // by routing id: its live connection
  std::unordered_map<int, std::string> fd_routing_id_;
  std::unordered_map<std::string, ClientState> clients_;
};

}  // namespace pong::server
