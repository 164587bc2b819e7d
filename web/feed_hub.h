#pragma once

// FeedHub: pong-web's subscriptions to the servers' frame streams, one per watched world,
// shared by every viewer of that world. A feed subscribes to the world's topic only
// ("world/<id>/"), so the server builds frames for the worlds someone watches and no others;
// it starts with a world's first viewer and stops after its last one leaves. Each frame is
// checked (pong::client::DecodeFrame), encoded once (web/frame_message.h) and offered to every
// viewer, which queues or drops it (web/viewer_queue.h): a slow viewer never slows a feed.
// With telemetry endpoints (bootstrap-agent --telemetry), a feed also subscribes to the world's
// topic there and offers each message, as JSON, beside the frames. And each feed asks the
// world's server for its ground truth after the frames it receives (GetGroundTruth, as an
// ordinary client), where the server serves it: a server started with --ground-truth, to the
// world's owner. Where it does not, the feed says why once (a "truth_status" message, given
// again to every viewer that joins) and asks no more.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "common/mutex.h"
#include "pong/client/client.h"
#include "pong/common/status.h"
#include "web/viewer_command.h"

namespace pong::web {

// Receives a feed's frames (binary, web/frame_message.h) and the agent's telemetry of the
// same world (JSON text, docs/WEB.md). Called from the feed's threads; must not block.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void Offer(WorldRef world, std::shared_ptr<const std::string> frame_message) = 0;
  virtual void OfferText(std::shared_ptr<const std::string> text) = 0;
};

class FeedHub {
 public:
  // `servers[i]` and `streams[i]` are source i's request and stream endpoints; `telemetry`
  // the agents' telemetry endpoints (any number); `options` carries the CURVE keys (for
  // both).
  FeedHub(std::vector<std::string> servers, std::vector<std::string> streams,
          std::vector<std::string> telemetry, pong::client::ClientOptions options);
  ~FeedHub();  // stops every feed
  FeedHub(const FeedHub&) = delete;
  FeedHub& operator=(const FeedHub&) = delete;

  // Adds `sink` to `world`'s feed, starting it if needed. The hub keeps a weak reference.
  // Thread-safe; `world.source` must be in range.
  void Watch(WorldRef world, const std::shared_ptr<FrameSink>& sink) EXCLUDES(mutex_);
  // Removes `sink` from `world`'s feed; the last one out stops it. Thread-safe.
  void Unwatch(WorldRef world, const FrameSink* sink) EXCLUDES(mutex_);

  // The size of `world`'s frames, once its feed received one.
  std::optional<std::pair<int, int>> FrameSize(WorldRef world) const EXCLUDES(mutex_);
  size_t feeds() const EXCLUDES(mutex_);
  uint64_t frames_received() const { return frames_received_.load(); }
  uint64_t bad_frames() const { return bad_frames_.load(); }  // failed DecodeFrame: not sent
  uint64_t telemetry_received() const { return telemetry_received_.load(); }
  uint64_t truth_received() const { return truth_received_.load(); }  // GroundTruth replies

  // Ground-truth requests per second per watched world, at most: no more than a page paints.
  static constexpr int kMaxTruthPerSecond = 120;

 private:
  struct Feed;
  void Run(Feed& feed);
  void RunTelemetry(Feed& feed);
  void RunTruth(Feed& feed);
  // Sets the feed's truth status (what every viewer, and each that joins, is told).
  void SetTruthStatus(Feed& feed, bool available, std::string_view reason,
                      std::string_view message);
  void Offer(Feed& feed, const std::shared_ptr<const std::string>& message, bool text);
  void ReapStopped() REQUIRES(mutex_);

  const std::vector<std::string> servers_;
  const std::vector<std::string> streams_;
  const std::vector<std::string> telemetry_;
  const pong::client::ClientOptions options_;
  mutable p2p::Mutex mutex_;
  std::map<WorldRef, std::unique_ptr<Feed>> feeds_ GUARDED_BY(mutex_);
  // Feeds asked to stop, joined once their thread has ended (never on the caller's thread
  // while it waits for a receive to time out).
  std::vector<std::unique_ptr<Feed>> stopping_ GUARDED_BY(mutex_);
  std::map<WorldRef, std::pair<int, int>> sizes_ GUARDED_BY(mutex_);
  std::atomic<uint64_t> frames_received_{0};
  std::atomic<uint64_t> bad_frames_{0};
  std::atomic<uint64_t> telemetry_received_{0};
  std::atomic<uint64_t> truth_received_{0};
};

}  // namespace pong::web
