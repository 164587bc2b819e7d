#include "web/viewer_queue.h"

#include <fmt/format.h>

#include <algorithm>

namespace pong::web {
namespace {

// Whether the window holds `message` back: a frame while `window` frames are in flight.
bool HeldByWindow(const OutgoingMessage& message, size_t window, uint64_t in_flight) {
  return window > 0 && message.frame() && in_flight >= window;
}

}  // namespace

bool ViewerQueue::Sendable(const OutgoingMessage& message) const {
  return !HeldByWindow(message, window_, frames_sent_ - frames_acked_);
}

bool ViewerQueue::StartIfSendable() {
  if (writing_ || closed_) return false;
  const size_t window = window_;
  const uint64_t in_flight = frames_sent_ - frames_acked_;
  if (std::all_of(items_.begin(), items_.end(),
                  [&](const OutgoingMessage& m) { return HeldByWindow(m, window, in_flight); })) {
    return false;
  }
  writing_ = true;
  return true;
}

bool ViewerQueue::Push(OutgoingMessage message) {
  p2p::MutexLock lock(mutex_);
  if (closed_) return false;
  if (message.droppable) {
    auto replaced = items_.end();
    if (window_ > 0 && message.frame()) {
      replaced = std::find_if(items_.begin(), items_.end(), [&](const OutgoingMessage& m) {
        return m.frame() && m.world == message.world;
      });
    }
    if (replaced == items_.end() && frames_ == capacity_) {
      replaced = std::find_if(items_.begin(), items_.end(),
                              [](const OutgoingMessage& m) { return m.droppable; });
    }
    if (replaced != items_.end()) {
      items_.erase(replaced);
      --frames_;
      ++dropped_;
    }
    ++frames_;
  }
  const bool sendable = Sendable(message);
  items_.push_back(std::move(message));
  if (writing_ || !sendable) return false;
  writing_ = true;
  return true;
}

std::optional<OutgoingMessage> ViewerQueue::Pop() {
  p2p::MutexLock lock(mutex_);
  const size_t window = window_;
  const uint64_t in_flight = frames_sent_ - frames_acked_;
  const auto next = std::find_if(items_.begin(), items_.end(), [&](const OutgoingMessage& m) {
    return !HeldByWindow(m, window, in_flight);
  });
  if (next == items_.end()) {
    writing_ = false;
    return std::nullopt;
  }
  OutgoingMessage message = std::move(*next);
  items_.erase(next);
  if (message.droppable) --frames_;
  if (message.frame()) ++frames_sent_;
  ++popped_;
  return message;
}

void ViewerQueue::Close() {
  p2p::MutexLock lock(mutex_);
  closed_ = true;
}

bool ViewerQueue::SetWindow(size_t frames) {
  p2p::MutexLock lock(mutex_);
  window_ = frames;
  return StartIfSendable();
}

p2p::Result<bool> ViewerQueue::Ack(uint64_t frames) {
  p2p::MutexLock lock(mutex_);
  const uint64_t in_flight = frames_sent_ - frames_acked_;
  if (frames > in_flight) {
    return p2p::InvalidArgument(
        fmt::format("an ack of {} frames, but {} were sent and not acknowledged yet; ack each "
                    "frame once, after drawing it",
                    frames, in_flight));
  }
  frames_acked_ += frames;
  return StartIfSendable();
}

uint64_t ViewerQueue::dropped() const {
  p2p::MutexLock lock(mutex_);
  return dropped_;
}

uint64_t ViewerQueue::popped() const {
  p2p::MutexLock lock(mutex_);
  return popped_;
}

uint64_t ViewerQueue::in_flight() const {
  p2p::MutexLock lock(mutex_);
  return frames_sent_ - frames_acked_;
}

}  // namespace pong::web
