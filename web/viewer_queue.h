#pragma once

// ViewerQueue: what pong-web has yet to send one browser, bounded so that a slow browser
// cannot make the gateway grow: when it holds `capacity` droppable messages (frames and the
// agent's telemetry), a new one drops the oldest (the newest are kept) and the drop is
// counted. Replies and errors are never dropped and do not count against the capacity; a
// viewer gets one per command it sends.
//
// A viewer that acknowledges the frames it has drawn (the "ack" command) gets a window as
// well: at most `window` frames are in flight to it (sent and not acknowledged), so the frames
// that wait for it wait here, where the gateway sees them, and not in the sockets' buffers
// and the browser's receive queue; a frame that waits is replaced by a newer frame of the
// same world (the replaced one counted as dropped). Its lag is then bounded by the window,
// whatever the browser's speed. Replies and telemetry are not held by the window.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "common/mutex.h"
#include "pong/common/status.h"
#include "web/viewer_command.h"

namespace pong::web {

struct OutgoingMessage {
  std::shared_ptr<const std::string> bytes;  // shared by every viewer of the same frame
  bool text = false;                         // a JSON text message, else a binary frame
  bool droppable = true;                     // a frame or telemetry, else a reply
  WorldRef world{};                          // a frame's world (with a window: replaced)

  bool frame() const { return droppable && !text; }
};

// Thread-safe: producers (the feeds' threads) Push, one writer (the viewer's I/O) Pops.
class ViewerQueue {
 public:
  explicit ViewerQueue(size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  // Adds `message`. True when the writer was idle and must be started (it then Pops until
  // Pop returns nullopt); false when a write is under way, when `message` is a frame the
  // window holds back, or after Close (`message` is discarded).
  bool Push(OutgoingMessage message) EXCLUDES(mutex_);
  // The next message to send, oldest first, passing over the frames the window holds back;
  // nullopt when there is none, which marks the writer idle.
  std::optional<OutgoingMessage> Pop() EXCLUDES(mutex_);
  // Accepts nothing more; what is queued can still be popped.
  void Close() EXCLUDES(mutex_);

  // Frames in flight at most from now on (0 = no window, the default). True when the writer
  // was idle and must be started because frames may go again.
  bool SetWindow(size_t frames) EXCLUDES(mutex_);
  // The viewer has drawn `frames` more of the frames sent to it. True when the writer was
  // idle and must be started; kInvalidArgument when that is more frames than are in flight.
  p2p::Result<bool> Ack(uint64_t frames) EXCLUDES(mutex_);

  uint64_t dropped() const EXCLUDES(mutex_);    // frames dropped: the queue full, or replaced
  uint64_t popped() const EXCLUDES(mutex_);     // messages handed to the writer
  uint64_t in_flight() const EXCLUDES(mutex_);  // frames handed to the writer, not acknowledged

 private:
  bool Sendable(const OutgoingMessage& message) const REQUIRES(mutex_);
  // Marks the writer busy when a message may be popped; true when it was idle.
  bool StartIfSendable() REQUIRES(mutex_);

  const size_t capacity_;
  mutable p2p::Mutex mutex_;
  std::deque<OutgoingMessage> items_ GUARDED_BY(mutex_);
  size_t frames_ GUARDED_BY(mutex_) = 0;  // droppable messages in items_
  size_t window_ GUARDED_BY(mutex_) = 0;
  bool writing_ GUARDED_BY(mutex_) = false;
  bool closed_ GUARDED_BY(mutex_) = false;
  uint64_t dropped_ GUARDED_BY(mutex_) = 0;
  uint64_t popped_ GUARDED_BY(mutex_) = 0;
  uint64_t frames_sent_ GUARDED_BY(mutex_) = 0;
  uint64_t frames_acked_ GUARDED_BY(mutex_) = 0;
};

}  // namespace pong::web
