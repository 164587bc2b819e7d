#include "bench/bench_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <vector>

namespace pong::bench {
namespace {

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
}

double MedianOf(const std::vector<RowFigures>& rounds,
                const std::function<double(const RowFigures&)>& field) {
  std::vector<double> values;
  values.reserve(rounds.size());
  for (const RowFigures& f : rounds) values.push_back(field(f));
  return Median(std::move(values));
}

RowFigures Medians(const std::vector<RowFigures>& rounds) {
  RowFigures m;
  m.steps_per_second = MedianOf(rounds, [](const RowFigures& f) { return f.steps_per_second; });
  m.p50_us = MedianOf(rounds, [](const RowFigures& f) { return f.p50_us; });
  m.p99_us = MedianOf(rounds, [](const RowFigures& f) { return f.p99_us; });
  m.cpu_us = MedianOf(rounds, [](const RowFigures& f) { return f.cpu_us; });
  if (!rounds.empty() && rounds.front().server_cpu_us) {
    m.server_cpu_us =
        MedianOf(rounds, [](const RowFigures& f) { return f.server_cpu_us.value_or(0); });
  }
  for (const RowFigures& f : rounds) m.round_trips += f.round_trips;
  return m;
}

double XBare(const RowFigures& row, const RowFigures& bare) {
  return bare.steps_per_second / row.steps_per_second;
}

double XBareP50(const RowFigures& row, const RowFigures& bare) { return row.p50_us / bare.p50_us; }

std::string ThreadsName(const BenchRow& row) {
  return *row.server_threads > 0 ? std::to_string(*row.server_threads) : "-";
}

std::string_view SecurityName(const BenchRow& row) {
  return Name(row.curve ? Security::kCurve : Security::kPlain);
}

std::string_view MetricsName(const BenchRow& row) {
  return Name(row.metrics ? MetricsMode::kOn : MetricsMode::kOff);
}

nlohmann::json FiguresJson(const RowFigures& f) {
  nlohmann::json json = {
      {"steps_per_second", f.steps_per_second}, {"p50_us", f.p50_us}, {"p99_us", f.p99_us},
      {"round_trips", f.round_trips},           {"cpu_us", f.cpu_us}, {"server_cpu_us", nullptr}};
  if (f.server_cpu_us) json["server_cpu_us"] = *f.server_cpu_us;
  return json;
}

// A server's CPU per world-step, "-" when the server ran inside pong-bench.
std::string ServerCpu(const RowFigures& f) {
  return f.server_cpu_us ? fmt::format("{:.2f}", *f.server_cpu_us) : std::string("-");
}

}  // namespace

RowSummary Summarize(const RowResult& result) {
  RowSummary summary;
  summary.figures = Medians(result.rounds);
  summary.bare = Medians(result.bare_rounds);
  std::vector<double> ratios;
  std::vector<double> p50_ratios;
  for (size_t i = 0; i < result.rounds.size() && i < result.bare_rounds.size(); ++i) {
    ratios.push_back(XBare(result.rounds[i], result.bare_rounds[i]));
    p50_ratios.push_back(XBareP50(result.rounds[i], result.bare_rounds[i]));
  }
  summary.x_bare = Median(std::move(ratios));
  summary.x_bare_p50 = Median(std::move(p50_ratios));
  return summary;
}

void PrintTable(const BenchReport& report, std::FILE* out) {
  const BenchOptions& o = report.options;
  fmt::print(out,
             "# pong-bench: medians of {} interleaved rounds, {:.2f} s per row and round after "
             "{:.2f} s of warm-up; load average {:.2f} {:.2f} {:.2f} before, {:.2f} {:.2f} "
             "{:.2f} after\n",
             o.rounds, o.timing.seconds, o.timing.warmup_seconds, report.load_before[0],
             report.load_before[1], report.load_before[2], report.load_after[0],
             report.load_after[1], report.load_after[2]);
  fmt::print(
      out,
      "# K: world-steps per batch, requests in flight when pipelined; x_bare: time per "
      "round trip over the bare ZeroMQ echo's with the same payloads (x_bare_p50: of the median "
      "round trips); cpu_us: CPU (user + system) per world-step of pong-bench's process (the "
      "client, and the server when it runs inside pong-bench), srv_cpu_us: of the server's "
      "process when it is another one; the tcp and ipc echo ran {}\n",
      o.bare_thread ? "on a thread of pong-bench (--bare-server thread)"
                    : "in a child process, as pong-server does");
  fmt::print(out,
             "{:<9} {:<9} {:>4} {:<9} {:>7} {:<8} {:<7} {:>7} {:>8} {:>10} {:>8} {:>8} {:>7} "
             "{:>10} {:>12} {:>11} {:>11} {:>11} {:>15} {:>6} {:>10}\n",
             "transport", "mode", "K", "frames", "threads", "security", "metrics", "req_B",
             "reply_B", "steps/s", "p50_us", "p99_us", "cpu_us", "srv_cpu_us", "bare_steps/s",
             "bare_p50_us", "bare_p99_us", "bare_cpu_us", "bare_srv_cpu_us", "x_bare",
             "x_bare_p50");
  for (const RowResult& result : report.results) {
    if (result.row.bare()) continue;
    const RowSummary s = Summarize(result);
    const RowShape& shape = result.row.shape;
    fmt::print(
        out,
        "{:<9} {:<9} {:>4} {:<9} {:>7} {:<8} {:<7} {:>7} {:>8} {:>10.0f} {:>8.1f} {:>8.1f} "
        "{:>7.2f} {:>10} {:>12.0f} {:>11.1f} {:>11.1f} {:>11.2f} {:>15} {:>6.2f} {:>10.2f}\n",
        Name(shape.transport), Name(shape.mode), shape.k, Name(shape.frames),
        ThreadsName(result.row), SecurityName(result.row), MetricsName(result.row),
        result.sizes.request_bytes, result.sizes.reply_bytes, s.figures.steps_per_second,
        s.figures.p50_us, s.figures.p99_us, s.figures.cpu_us, ServerCpu(s.figures),
        s.bare.steps_per_second, s.bare.p50_us, s.bare.p99_us, s.bare.cpu_us, ServerCpu(s.bare),
        s.x_bare, s.x_bare_p50);
  }
  if (o.bare_busy_poll_us > 0) {
    fmt::print(out, "# the bare rows' client busy-polled {} us before each blocking receive\n",
               o.bare_busy_poll_us);
  }
  if (o.busy_poll_us > 0) {
    fmt::print(out,
               "# the project rows' client busy-polled {} us before each blocking receive "
               "(ClientOptions::busy_poll_us)\n",
               o.busy_poll_us);
  }
  if (o.server_busy_poll_us > 0) {
    fmt::print(out,
               "# the servers (pong-server, the inproc server, the bare echo) busy-polled {} us "
               "before each blocking receive\n",
               o.server_busy_poll_us);
  }
  for (const std::string& note : report.notes) fmt::print(out, "# note: {}\n", note);
  std::fflush(out);
}

nlohmann::json ToJson(const BenchReport& report) {
  const BenchOptions& o = report.options;
  nlohmann::json rows = nlohmann::json::array();
  for (const RowResult& result : report.results) {
    if (result.row.bare()) continue;
    const RowSummary s = Summarize(result);
    const RowShape& shape = result.row.shape;
    nlohmann::json rounds = nlohmann::json::array();
    for (size_t i = 0; i < result.rounds.size(); ++i) {
      rounds.push_back({{"row", FiguresJson(result.rounds[i])},
                        {"bare", FiguresJson(result.bare_rounds[i])},
                        {"x_bare", XBare(result.rounds[i], result.bare_rounds[i])},
                        {"x_bare_p50", XBareP50(result.rounds[i], result.bare_rounds[i])}});
    }
    nlohmann::json row = {{"transport", Name(shape.transport)},
                          {"mode", Name(shape.mode)},
                          {"k", shape.k},
                          {"frames", Name(shape.frames)},
                          {"threads", nullptr},
                          {"security", SecurityName(result.row)},
                          {"metrics", MetricsName(result.row)},
                          {"request_bytes", result.sizes.request_bytes},
                          {"reply_bytes", result.sizes.reply_bytes},
                          {"median", FiguresJson(s.figures)},
                          {"bare_median", FiguresJson(s.bare)},
                          {"x_bare", s.x_bare},
                          {"x_bare_p50", s.x_bare_p50},
                          {"rounds", std::move(rounds)}};
    if (*result.row.server_threads > 0) row["threads"] = *result.row.server_threads;
    rows.push_back(std::move(row));
  }
  return {{"rounds", o.rounds},
          {"seconds_per_row", o.timing.seconds},
          {"warmup_seconds", o.timing.warmup_seconds},
          {"bare_busy_poll_us", o.bare_busy_poll_us},
          {"busy_poll_us", o.busy_poll_us},
          {"server_busy_poll_us", o.server_busy_poll_us},
          {"seed", o.seed},
          {"pong_server", o.pong_server},
          {"bare_server", o.bare_thread ? "thread" : "process"},
          {"pong_server_threads_flag", report.threads_flag},
          {"load_average_before", report.load_before},
          {"load_average_after", report.load_after},
          {"notes", report.notes},
          {"rows", std::move(rows)}};
}

}  // namespace pong::bench
