#pragma once

// TelemetryPublisher: the ZeroMQ PUB socket of `bootstrap-agent --telemetry ENDPOINT`, on which
// trials publish what they perceive (pong.telemetry.v1, docs/protocol.md "Agent telemetry").
// It never waits for a subscriber: a message is sent without blocking or dropped (and
// counted) when the socket's queue is full. It is an XPUB socket, so it knows which topics
// are subscribed: a trial asks Wanted(topic) first and builds no message nobody would get.
//
// Thread-safe: the trials of an experiment's jobs share one publisher (a mutex guards the
// socket). Move-only through its unique_ptr.

#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <string_view>

#include "common/mutex.h"
#include "pong/common/status.h"
#include "pong/telemetry/v1/telemetry.pb.h"

namespace bootstrap::telemetry {

class TelemetryPublisher {
 public:
  // Binds a PUB socket at `endpoint` (tcp://127.0.0.1:PORT, ipc://...; a tcp port of * picks a
  // free one, see endpoint()). kInvalidArgument naming the endpoint when ZeroMQ refuses it.
  static p2p::Result<std::unique_ptr<TelemetryPublisher>> Bind(const std::string& endpoint);
  ~TelemetryPublisher();
  TelemetryPublisher(const TelemetryPublisher&) = delete;
  TelemetryPublisher& operator=(const TelemetryPublisher&) = delete;

  // The topic of a world's messages: "world/<id>/".
  static std::string Topic(uint64_t world_id);
  // Whether some subscription prefixes `topic`. Subscriptions are read every
  // kSubscriptionCheckCalls calls, so a new subscriber is seen after that many frames at most.
  bool Wanted(std::string_view topic) EXCLUDES(mutex_);
  // Publishes `message` on `topic`, or drops it when the send queue (kSendQueueMessages) is
  // full.
  void Publish(std::string_view topic, const pong::telemetry::v1::Telemetry& message)
      EXCLUDES(mutex_);

  const std::string& endpoint() const { return endpoint_; }  // as bound (the port chosen)
  uint64_t published() const EXCLUDES(mutex_);
  uint64_t dropped() const EXCLUDES(mutex_);

  // Messages queued per subscriber before further ones are dropped (ZMQ_SNDHWM).
  static constexpr int kSendQueueMessages = 1000;
  static constexpr uint64_t kSubscriptionCheckCalls = 64;

 private:
  struct Socket;
  TelemetryPublisher(std::unique_ptr<Socket> socket, std::string endpoint);
  void ReadSubscriptions() REQUIRES(mutex_);

  mutable p2p::Mutex mutex_;
  std::unique_ptr<Socket> socket_ PT_GUARDED_BY(mutex_);
  std::string buffer_ GUARDED_BY(mutex_);
  std::multiset<std::string> subscriptions_ GUARDED_BY(mutex_);
  uint64_t calls_ GUARDED_BY(mutex_) = 0;
  uint64_t published_ GUARDED_BY(mutex_) = 0;
  uint64_t dropped_ GUARDED_BY(mutex_) = 0;
  const std::string endpoint_;
};

}  // namespace bootstrap::telemetry
