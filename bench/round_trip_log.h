#pragma once

// RoundTripLog: the clock of one row's run. The run warms up, then is measured for a fixed
// time; every round trip received inside the measured window counts its world-steps and its
// latency (from its request's send to its reply's arrival). RowFigures are what a row reports.

#include <chrono>
#include <cstdint>
#include <vector>

namespace pong::bench {

using Clock = std::chrono::steady_clock;

// Seconds of warm-up (not counted) and of measurement, per row and round.
struct RowTiming {
  double warmup_seconds = 0.1;
  double seconds = 0.5;
};

struct RowFigures {
  double steps_per_second = 0;  // world-steps (Step or Reset items) per second
  double p50_us = 0;            // latency of a round trip, microseconds
  double p99_us = 0;
  uint64_t round_trips = 0;
};

class RoundTripLog {
 public:
  // Starts the clock now.
  explicit RoundTripLog(const RowTiming& timing);

  // True until warm-up and measurement are over and at least one round trip was counted.
  bool running() const { return Clock::now() < end_ || items_ == 0; }
  // Records a round trip whose request left at `sent` and whose reply carried `items`
  // world-steps; counted when it arrived (now) inside the measured window.
  void Add(Clock::time_point sent, int items);
  // Steps per second over the measured window up to the last counted arrival, and the latency
  // quantiles.
  RowFigures Figures();

 private:
  Clock::time_point measure_start_;
  Clock::time_point end_;
  Clock::time_point last_arrival_;
  uint64_t items_ = 0;
  std::vector<float> latency_us_;
};

}  // namespace pong::bench
