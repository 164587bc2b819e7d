#pragma once

// TickTimer: a timerfd that becomes readable at a given time of Clock, to the nanosecond the
// kernel keeps, so that the transport's thread can wait in one poll for a request or for the
// next real-time tick, whichever comes first. ZeroMQ's timeouts (ZMQ_RCVTIMEO, zmq_poll) count
// whole milliseconds, which would round a tick's wait down (to a busy zero-timeout wait) or up
// (a late tick). The transport's thread only.

#include "server/world_service.h"

namespace pong::server {

class TickTimer {
 public:
  // Throws std::system_error when no timerfd can be made.
  TickTimer();
  ~TickTimer();
  TickTimer(const TickTimer&) = delete;
  TickTimer& operator=(const TickTimer&) = delete;

  // Readable from `when` on (at once when it is past), until Clear.
  void ArmAt(Clock::time_point when);
  // Disarms it and clears its readability.
  void Clear();
  int fd() const { return fd_; }

 private:
  const int fd_;
};

}  // namespace pong::server
