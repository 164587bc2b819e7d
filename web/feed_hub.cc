#include "web/feed_hub.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "pong/client/frame_decoding.h"
#include "pong/client/stream_subscriber.h"
#include "web/frame_message.h"

namespace pong::web {

struct FeedHub::Feed {
  WorldRef world;
  std::atomic<bool> stop{false};
  std::atomic<bool> done{false};
  p2p::Mutex mutex;
  std::vector<std::weak_ptr<FrameSink>> sinks GUARDED_BY(mutex);
  std::thread thread;
};

FeedHub::FeedHub(std::vector<std::string> streams, pong::client::ClientOptions options)
    : streams_(std::move(streams)), options_(std::move(options)) {}

FeedHub::~FeedHub() {
  std::map<WorldRef, std::unique_ptr<Feed>> feeds;
  std::vector<std::unique_ptr<Feed>> stopping;
  {
    p2p::MutexLock lock(mutex_);
    feeds.swap(feeds_);
    stopping.swap(stopping_);
  }
  for (auto& [world, feed] : feeds) feed->stop.store(true);
  for (auto& [world, feed] : feeds) feed->thread.join();
  for (auto& feed : stopping) feed->thread.join();
}

void FeedHub::Watch(WorldRef world, const std::shared_ptr<FrameSink>& sink) {
  p2p::MutexLock lock(mutex_);
  ReapStopped();
  auto& feed = feeds_[world];
  if (!feed) {
    feed = std::make_unique<Feed>();
    feed->world = world;
    feed->thread = std::thread([this, raw = feed.get()] { Run(*raw); });
  }
  p2p::MutexLock sinks_lock(feed->mutex);
  feed->sinks.push_back(sink);
}

void FeedHub::Unwatch(WorldRef world, const FrameSink* sink) {
  p2p::MutexLock lock(mutex_);
  ReapStopped();
  const auto it = feeds_.find(world);
  if (it == feeds_.end()) return;
  bool empty = false;
  {
    p2p::MutexLock sinks_lock(it->second->mutex);
    auto& sinks = it->second->sinks;
    std::erase_if(sinks, [&](const std::weak_ptr<FrameSink>& s) {
      const auto held = s.lock();
      return held == nullptr || held.get() == sink;
    });
    empty = sinks.empty();
  }
  if (!empty) return;
  it->second->stop.store(true);
  stopping_.push_back(std::move(it->second));
  feeds_.erase(it);
}

void FeedHub::ReapStopped() {
  std::erase_if(stopping_, [](std::unique_ptr<Feed>& feed) {
    if (!feed->done.load()) return false;
    feed->thread.join();
    return true;
  });
}

std::optional<std::pair<int, int>> FeedHub::FrameSize(WorldRef world) const {
  p2p::MutexLock lock(mutex_);
  const auto it = sizes_.find(world);
  if (it == sizes_.end()) return std::nullopt;
  return it->second;
}

size_t FeedHub::feeds() const {
  p2p::MutexLock lock(mutex_);
  return feeds_.size();
}

void FeedHub::Run(Feed& feed) {
  const auto& stream = streams_[static_cast<size_t>(feed.world.source)];
  auto subscriber = pong::client::StreamSubscriber::Connect(stream, feed.world.world_id, options_);
  if (!subscriber.ok()) {
    fmt::print(stderr, "pong-web: cannot watch world {} at {}: {}\n", feed.world.world_id, stream,
               subscriber.status().message());
    feed.done.store(true);
    return;
  }
  p2p::BitFrame checked;
  std::vector<std::shared_ptr<FrameSink>> sinks;
  bool size_known = false;
  while (!feed.stop.load()) {
    auto message = subscriber->Next(100);
    if (!message) continue;
    const auto received = std::chrono::system_clock::now().time_since_epoch();
    frames_received_.fetch_add(1);
    if (!pong::client::DecodeFrame(message->observation().frame(), checked).ok()) {
      bad_frames_.fetch_add(1);
      continue;
    }
    if (!size_known) {
      p2p::MutexLock lock(mutex_);
      sizes_[feed.world] = {checked.width(), checked.height()};
      size_known = true;
    }
    auto bytes = std::make_shared<const std::string>(
        EncodeFrameMessage(static_cast<uint16_t>(feed.world.source), *message,
                           std::chrono::duration<double, std::milli>(received).count()));
    {
      p2p::MutexLock lock(feed.mutex);
      sinks.clear();
      for (const auto& weak : feed.sinks) {
        if (auto sink = weak.lock()) sinks.push_back(std::move(sink));
      }
    }
    for (const auto& sink : sinks) sink->Offer(bytes);
    sinks.clear();  // a closed viewer is freed here, not at the next frame
  }
  feed.done.store(true);
}

}  // namespace pong::web
