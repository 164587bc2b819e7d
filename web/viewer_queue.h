#pragma once

// ViewerQueue: what pong-web has yet to send one browser, bounded so that a slow browser
// cannot make the gateway grow: when it holds `capacity` droppable messages (frames and the
// agent's telemetry), a new one drops the oldest (the newest are kept) and the drop is
// counted. Replies and errors are never dropped and do not count against the capacity; a
// viewer gets one per command it sends.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "common/mutex.h"

namespace pong::web {

struct OutgoingMessage {
  std::shared_ptr<const std::string> bytes;  // shared by every viewer of the same frame
  bool text = false;                         // a JSON text message, else a binary frame
  bool droppable = true;                     // a frame or telemetry, else a reply
};

// Thread-safe: producers (the feeds' threads) Push, one writer (the viewer's I/O) Pops.
class ViewerQueue {
 public:
  explicit ViewerQueue(size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  // Adds `message`. True when the writer was idle and must be started (it then Pops until
  // Pop returns nullopt); false when a write is under way, or after Close (`message` is
  // discarded).
  bool Push(OutgoingMessage message) EXCLUDES(mutex_);
  // The next message to send, oldest first; nullopt when there is none, which marks the
  // writer idle.
  std::optional<OutgoingMessage> Pop() EXCLUDES(mutex_);
  // Accepts nothing more; what is queued can still be popped.
  void Close() EXCLUDES(mutex_);

  uint64_t dropped() const EXCLUDES(mutex_);  // frames dropped because the queue was full
  uint64_t popped() const EXCLUDES(mutex_);   // messages handed to the writer

 private:
  const size_t capacity_;
  mutable p2p::Mutex mutex_;
  std::deque<OutgoingMessage> items_ GUARDED_BY(mutex_);
  size_t frames_ GUARDED_BY(mutex_) = 0;
  bool writing_ GUARDED_BY(mutex_) = false;
  bool closed_ GUARDED_BY(mutex_) = false;
  uint64_t dropped_ GUARDED_BY(mutex_) = 0;
  uint64_t popped_ GUARDED_BY(mutex_) = 0;
};

}  // namespace pong::web
