#include "server/tick_timer.h"

#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <system_error>
#include <type_traits>

namespace pong::server {
namespace {

// steady_clock is CLOCK_MONOTONIC on Linux: its time points are the timer's absolute times.
static_assert(std::is_same_v<Clock, std::chrono::steady_clock>);

int MakeTimerFd() {
  const int fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "timerfd_create");
  return fd;
}

}  // namespace

TickTimer::TickTimer() : fd_(MakeTimerFd()) {}
TickTimer::~TickTimer() { close(fd_); }

void TickTimer::ArmAt(Clock::time_point when) {
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(when.time_since_epoch()).count();
  itimerspec spec{};
  // An all-zero time would disarm the timer: a time at or before the clock's start is the
  // earliest one instead, which is past, so the timer fires at once.
  spec.it_value.tv_sec = ns <= 0 ? 0 : static_cast<time_t>(ns / 1'000'000'000);
  spec.it_value.tv_nsec = ns <= 0 ? 1 : static_cast<long>(ns % 1'000'000'000);
  if (timerfd_settime(fd_, TFD_TIMER_ABSTIME, &spec, nullptr) != 0) {
    throw std::system_error(errno, std::generic_category(), "timerfd_settime");
  }
}

void TickTimer::Clear() {
  const itimerspec off{};
  timerfd_settime(fd_, 0, &off, nullptr);
  uint64_t expirations;
  [[maybe_unused]] const ssize_t n = read(fd_, &expirations, sizeof(expirations));
}

}  // namespace pong::server
