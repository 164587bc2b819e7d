#pragma once

// RoundTripLog: the clock of one row's run. The run warms up, then is measured for a fixed
// time; every round trip received inside the measured window counts its world-steps and its
// latency (from its request's send to its reply's arrival), and the CPU time spent from the first
// counted arrival to the end, per world-step counted after it: pong-bench's own process (the
// client, and the server when it runs inside pong-bench) and, when the server is a process of
// its own, that process. RowFigures are what a row reports.

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <optional>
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
  // CPU (user + system) per world-step, microseconds: of pong-bench's process (every thread:
  // the client, its ZeroMQ I/O thread, an in-process server), and of the server's process when
  // it is another one (nullopt: the server runs inside pong-bench).
  double cpu_us = 0;
  std::optional<double> server_cpu_us;
};

class RoundTripLog {
 public:
  // Starts the clock now. `server_pid` > 0: the server is that process, whose CPU is
  // measured too.
  explicit RoundTripLog(const RowTiming& timing, pid_t server_pid = 0);

  // True until warm-up and measurement are over and at least one round trip was counted.
  bool running() const { return Clock::now() < end_ || items_ == 0; }
  // Records a round trip whose request left at `sent` and whose reply carried `items`
  // world-steps; counted when it arrived (now) inside the measured window.
  void Add(Clock::time_point sent, int items);
  // Steps per second over the measured window up to the last counted arrival, the latency
  // quantiles and the CPU per world-step.
  RowFigures Figures();

 private:
  // CPU seconds so far of this process and of the server's (0 when it is this one).
  struct Cpu {
    double self = 0;
    double server = 0;
  };
  Cpu CpuNow() const;

  pid_t server_pid_;
  std::optional<Cpu> cpu_start_;  // at the first counted arrival
  uint64_t cpu_items_ = 0;        // world-steps counted after it
  Clock::time_point measure_start_;
  Clock::time_point end_;
  Clock::time_point last_arrival_;
  uint64_t items_ = 0;
  std::vector<float> latency_us_;
};

}  // namespace pong::bench
