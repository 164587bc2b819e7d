#include "server/connection_tracker.h"

#include <algorithm>

namespace pong::server {

bool ConnectionTracker::Rebinds(std::string_view routing_id, int fd) const {
  const auto peer = peers_.find(std::string(routing_id));
  if (peer == peers_.end() || peer->second.fd != fd) return true;
  const auto bound = fd_routing_id_.find(fd);
  return bound == fd_routing_id_.end() || bound->second != routing_id;
}

void ConnectionTracker::OnMessage(std::string_view routing_id, int fd, std::string_view client) {
  const std::string id(routing_id);
  // A descriptor now carrying another routing id's messages: that routing id's connection
  // closed unseen (the kernel reused its descriptor), so it is dropped here.
  if (auto bound = fd_routing_id_.find(fd); bound != fd_routing_id_.end() && bound->second != id) {
    if (auto other = peers_.find(bound->second); other != peers_.end() && other->second.fd == fd) {
      Drop(other, Clock::now());
    }
  }
  auto peer = peers_.find(id);
  if (peer == peers_.end()) {
    peer = peers_.emplace(id, Peer{fd, std::string(client)}).first;
    ++clients_[peer->second.client].connections;
  } else if (peer->second.fd != fd) {
    // The routing id moved to a new connection (router_handover): the old descriptor is no
    // longer its own.
    if (auto old = fd_routing_id_.find(peer->second.fd);
        old != fd_routing_id_.end() && old->second == id) {
      fd_routing_id_.erase(old);
    }
    peer->second.fd = fd;
  }
  fd_routing_id_[fd] = id;
}

std::optional<std::string> ConnectionTracker::OnDisconnected(int fd, Clock::time_point now) {
  const auto bound = fd_routing_id_.find(fd);
  if (bound == fd_routing_id_.end()) return std::nullopt;
  const auto peer = peers_.find(bound->second);
  fd_routing_id_.erase(bound);
  if (peer == peers_.end() || peer->second.fd != fd) return std::nullopt;
  std::string routing_id = peer->first;
  Drop(peer, now);
  return routing_id;
}

void ConnectionTracker::Drop(std::unordered_map<std::string, Peer>::iterator peer,
                             Clock::time_point now) {
  if (auto bound = fd_routing_id_.find(peer->second.fd);
      bound != fd_routing_id_.end() && bound->second == peer->first) {
    fd_routing_id_.erase(bound);
  }
  ClientState& client = clients_[peer->second.client];
  if (--client.connections == 0) client.orphaned_since = now;
  peers_.erase(peer);
}

std::vector<std::string> ConnectionTracker::TakeExpired(Clock::time_point now) {
  std::vector<std::string> expired;
  for (auto it = clients_.begin(); it != clients_.end();) {
    if (it->second.connections == 0 && now - it->second.orphaned_since >= grace_) {
      expired.push_back(it->first);
      it = clients_.erase(it);
    } else {
      ++it;
    }
  }
  return expired;
}

size_t ConnectionTracker::orphaned_clients() const {
  return static_cast<size_t>(std::count_if(
      clients_.begin(), clients_.end(), [](const auto& c) { return c.second.connections == 0; }));
}

}  // namespace pong::server
