#pragma once

// pong-bench's output: the medians over rounds of each project row beside those of its bare
// row, as a table for people and as JSON for scripts. x_bare is the median over rounds of the
// row's mean time per round trip divided by its bare row's in the same round (the bare rate
// over the row's rate): 1.00 is the transport's limit, 1.15 is 15% slower than it. x_bare_p50
// is the same ratio of median round trips, which a loaded machine's stalls disturb less.

#include <cstdio>
#include <nlohmann/json.hpp>

#include "bench/bench_runner.h"

namespace pong::bench {

// The median figures of a row over its rounds, its bare row's, and x_bare.
struct RowSummary {
  RowFigures figures;
  RowFigures bare;
  double x_bare = 0;
  double x_bare_p50 = 0;
};

RowSummary Summarize(const RowResult& result);

// A header comment (rounds, timing, load), then one line per project row, whitespace
// separated: transport mode K frames threads security metrics req_B reply_B steps/s p50_us p99_us
// cpu_us srv_cpu_us bare_steps/s bare_p50_us bare_p99_us bare_cpu_us bare_srv_cpu_us x_bare
// x_bare_p50. threads is "-" for the in-process server, srv_cpu_us and bare_srv_cpu_us "-" for a
// server inside pong-bench. Then the notes.
void PrintTable(const BenchReport& report, std::FILE* out);

// The same as an object: the options, the load, the notes and "rows", each row with its
// medians, its bare medians, x_bare, x_bare_p50 and every round's figures.
nlohmann::json ToJson(const BenchReport& report);

}  // namespace pong::bench
