#include "bench/round_trip_log.h"

#include <algorithm>
#include <cmath>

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

RoundTripLog::RoundTripLog(const RowTiming& timing)
    : measure_start_(Clock::now() + Seconds(timing.warmup_seconds)),
      end_(measure_start_ + Seconds(timing.seconds)) {
  latency_us_.reserve(1 << 16);
}

void RoundTripLog::Add(Clock::time_point sent, int items) {
  const Clock::time_point now = Clock::now();
  if (now < measure_start_) return;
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
  return figures;
}

}  // namespace pong::bench
