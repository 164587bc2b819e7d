#include "web/viewer_queue.h"

#include <algorithm>

namespace pong::web {

bool ViewerQueue::Push(OutgoingMessage message) {
  p2p::MutexLock lock(mutex_);
  if (closed_) return false;
  if (message.droppable) {
    if (frames_ == capacity_) {
      const auto oldest = std::find_if(items_.begin(), items_.end(),
                                       [](const OutgoingMessage& m) { return m.droppable; });
      items_.erase(oldest);
      --frames_;
      ++dropped_;
    }
    ++frames_;
  }
  items_.push_back(std::move(message));
  if (writing_) return false;
  writing_ = true;
  return true;
}

std::optional<OutgoingMessage> ViewerQueue::Pop() {
  p2p::MutexLock lock(mutex_);
  if (items_.empty()) {
    writing_ = false;
    return std::nullopt;
  }
  OutgoingMessage next = std::move(items_.front());
  items_.pop_front();
  if (next.droppable) --frames_;
  ++popped_;
  return next;
}

void ViewerQueue::Close() {
  p2p::MutexLock lock(mutex_);
  closed_ = true;
}

uint64_t ViewerQueue::dropped() const {
  p2p::MutexLock lock(mutex_);
  return dropped_;
}

uint64_t ViewerQueue::popped() const {
  p2p::MutexLock lock(mutex_);
  return popped_;
}

}  // namespace pong::web
