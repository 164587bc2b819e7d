#include "bench/round_trip_log.h"

#include <algorithm>
#include <cmath>

#include "bench/process_cpu.h"

namespace pong::bench {
namespace {

std::chrono::nanoseconds Seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

// The q-quantile of `sorted` (nearest rank).
double Quantile(const std::vector<float>& sorted, double q) {
  if (sorted.empty()) return 0;
  const auto i = static_cast<size_t>(std::lround(q * static_cast<double>(sorted.size() - 1)));
  return sorted[std::min(sorted.size() - 1, i)];
}

}  // namespace

RoundTripLog::RoundTripLog(const RowTiming& timing, pid_t server_pid)
    : server_pid_(server_pid),
      measure_start_(Clock::now() + Seconds(timing.warmup_seconds)),
      end_(measure_start_ + Seconds(timing.seconds)) {
  latency_us_.reserve(1 << 16);
}

void RoundTripLog::Add(Clock::time_point sent, int items) {
  const Clock::time_point now = Clock::now();
  if (now < measure_start_) return;
  // The CPU clocks start at the first counted arrival; the world-steps of that round trip were
  // served before them.
  if (cpu_start_) {
    cpu_items_ += static_cast<uint64_t>(items);
  } else {
    cpu_start_ = CpuNow();
  }
  last_arrival_ = now;
  items_ += static_cast<uint64_t>(items);
  latency_us_.push_back(std::chrono::duration<float, std::micro>(now - sent).count());
}

RowFigures RoundTripLog::Figures() {
  RowFigures figures;
  std::sort(latency_us_.begin(), latency_us_.end());
  const double seconds = std::chrono::duration<double>(last_arrival_ - measure_start_).count();
  figures.steps_per_second = static_cast<double>(items_) / std::max(seconds, 1e-9);
  figures.p50_us = Quantile(latency_us_, 0.5);
  figures.p99_us = Quantile(latency_us_, 0.99);
  figures.round_trips = latency_us_.size();
  if (server_pid_ > 0) figures.server_cpu_us = 0;
  if (cpu_start_ && cpu_items_ > 0) {
    const Cpu end = CpuNow();
    const auto per_step = [this](double cpu_seconds) {
      return cpu_seconds * 1e6 / static_cast<double>(cpu_items_);
    };
    figures.cpu_us = per_step(end.self - cpu_start_->self);
    if (server_pid_ > 0) figures.server_cpu_us = per_step(end.server - cpu_start_->server);
  }
  return figures;
}

RoundTripLog::Cpu RoundTripLog::CpuNow() const {
  Cpu cpu{.self = SelfCpuSeconds(), .server = 0};
  if (server_pid_ > 0) cpu.server = ProcessCpuSeconds(server_pid_).value_or(0);
  return cpu;
}

}  // namespace pong::bench
