#pragma once

// XpubSink: the frame stream's StreamSink over an XPUB socket. It tracks which topics have
// subscribers, so frames are only built for worlds someone watches (XPUB passes a topic's
// first subscribe and last unsubscribe). Shard threads publish too, so the socket and the
// topics are behind a lock (ZeroMQ allows a socket to move between threads with a full memory
// barrier, which the lock is). Thread-safe.

#include <atomic>
#include <set>
#include <string>
#include <string_view>

#include "common/mutex.h"
#include "server/world_service.h"

namespace zmq {
class message_t;
class socket_t;
}  // namespace zmq

namespace pong::server {

class XpubSink final : public StreamSink {
 public:
  // Publishes on `socket` (borrowed; null: no stream, nothing is wanted).
  explicit XpubSink(zmq::socket_t* socket) : socket_(socket) {}

  bool Wants(std::string_view topic) override EXCLUDES(mutex_);
  // Non-blocking: a slow spectator loses frames (PUB semantics), the server never waits.
  void Publish(std::string_view topic, const pong::v1::StreamFrame& frame) override
      EXCLUDES(mutex_);
  // Reads the subscription messages waiting on the XPUB socket.
  void ReadSubscriptions() EXCLUDES(mutex_);

 private:
  // Handles one subscription message from the XPUB socket.
  void OnSubscription(const zmq::message_t& msg) REQUIRES(mutex_);

  zmq::socket_t* const socket_;
  p2p::Mutex mutex_;
  std::atomic<bool> any_{false};  // some topic has a subscriber
  std::set<std::string> topics_ GUARDED_BY(mutex_);
  std::string buffer_ GUARDED_BY(mutex_);
};

}  // namespace pong::server
