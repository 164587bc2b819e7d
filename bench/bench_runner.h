#pragma once

// RunBench: pong-bench's measurement. It plans the rows (bench/bench_row.h), starts
// the servers they need once (a bare echo server per transport, a child process over tcp and
// ipc as the pong-server is; a pong-server child per loopback transport and thread count; an
// in-process server for inproc, an embedded server for embedded), measures every
// shape's payload sizes, then runs all rows in each round, alternating the order between
// rounds (forwards, backwards) so that a drift of the machine's load hits every row alike.

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_row.h"
#include "bench/round_trip_log.h"
#include "pong/common/status.h"

namespace pong::bench {

struct BenchOptions {
  std::vector<Transport> transports = {Transport::kTcp, Transport::kIpc, Transport::kInproc,
                                       Transport::kEmbedded};
  std::vector<Mode> modes = {Mode::kLockStep, Mode::kPipelined, Mode::kBatch};
  std::vector<int> batch_sizes = {1, 16, 64, 256};  // world-steps per Batch, 1..1024
  int depth = 8;                                    // requests in flight when pipelined, >= 1
  std::vector<Frames> frames = {Frames::kPacked, Frames::kRowRuns};
  std::vector<int> threads = {1, 2};  // pong-server threads of the tcp and ipc rows, >= 1
  RowTiming timing;
  // > 0: the bare rows' client spins this many microseconds before each blocking receive.
  int bare_busy_poll_us = 0;
  // > 0: the project rows' client spins this many microseconds before each blocking receive.
  int busy_poll_us = 0;
  // > 0: the servers (pong-server children, the inproc server, the bare echo) spin this many
  // microseconds before each blocking receive.
  int server_busy_poll_us = 0;
  // The project rows over tcp and ipc: plain, and over CURVE with keys made for the run.
  std::vector<Security> security = {Security::kPlain};
  std::vector<MetricsMode> metrics = {MetricsMode::kOff};
  int rounds = 3;  // >= 1
  uint64_t seed = 1;
  std::string pong_server;  // the pong-server binary (needed by tcp and ipc rows only)
  // The bare echo of the tcp and ipc rows: a child process (pong-bench-echo at `bare_echo`),
  // like the pong-server of the project's rows; with `bare_thread`, a thread of pong-bench (its
  // round trips then cross no process boundary, which on a virtual machine saves ~10 us).
  bool bare_thread = false;
  std::string bare_echo;
};

// One row's figures, round by round, with its bare row's of the same round.
struct RowResult {
  BenchRow row;
  PayloadSizes sizes;
  std::vector<RowFigures> rounds;
  std::vector<RowFigures> bare_rounds;  // empty for a bare row
};

struct BenchReport {
  BenchOptions options;
  bool threads_flag = false;            // the pong-server binary takes --threads
  std::vector<RowResult> results;       // in table order, bare rows included
  std::vector<std::string> notes;       // rows left out and why
  std::array<double, 3> load_before{};  // /proc/loadavg (1, 5, 15 min) before and after
  std::array<double, 3> load_after{};
};

// Runs the whole bench, printing a line per round to `progress` (nullptr: silent). A row that
// fails (a server error, a timeout) fails the run with its description and the error.
p2p::Result<BenchReport> RunBench(const BenchOptions& options, std::FILE* progress);

}  // namespace pong::bench
