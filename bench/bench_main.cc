// pong-bench: the project's Step beside a bare ZeroMQ echo of the same payload sizes, measured
// in the same run. See bench/README.md and docs/PERFORMANCE.md.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "bench/bench_report.h"
#include "bench/bench_runner.h"

namespace {

using pong::bench::BenchOptions;

// Parses every name of `names` with `parse` into `out`; false (after printing why) on one it
// does not know.
template <typename E, typename Parse>
bool ParseAll(const std::vector<std::string>& names, const char* option, Parse parse,
              std::vector<E>& out) {
  out.clear();
  for (const std::string& name : names) {
    auto value = parse(name, option);
    if (!value.ok()) {
      fmt::print(stderr, "pong-bench: {}\n", value.status().message());
      return false;
    }
    out.push_back(*value);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) try {
  BenchOptions options;
  options.pong_server = PONG_SERVER_BINARY;
  options.bare_echo = PONG_BENCH_ECHO_BINARY;
  std::string bare_server = "process";
  std::vector<std::string> transports = {"tcp", "ipc", "inproc", "embedded"};
  std::vector<std::string> modes = {"lock-step", "pipelined", "batch"};
  std::vector<std::string> frames = {"packed", "row-runs"};
  std::vector<std::string> security = {"plain"};
  std::vector<std::string> metrics = {"off"};
  std::string json_path;
  bool quiet = false;

  CLI::App app{
      "pong-bench: steps/s and round-trip latency of the project's Step (lock-step, pipelined, "
      "batched) against a real pong-server and an in-process server, each beside a bare ZeroMQ "
      "DEALER/ROUTER echo of the same payload sizes measured in the same rounds"};
  app.add_option("--transports", transports,
                 "tcp, ipc (a pong-server child), inproc (server::Server on an inproc:// socket), "
                 "embedded (server::EmbeddedServer, bootstrap-agent's default)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--modes", modes,
                 "lock-step (one Step at a time), pipelined (--depth Steps in flight, one world "
                 "each), batch (one Batch of K world-steps at a time)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--batch-sizes", options.batch_sizes, "K of the batch rows")
      ->delimiter(',')
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--depth", options.depth, "Requests in flight of the pipelined rows")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--frames", frames,
                 "Frame encodings: packed, row-runs, row-delta (lock-step and batch rows only)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--threads", options.threads,
                 "pong-server threads of the tcp and ipc rows (needs a pong-server with "
                 "--threads; without it only 1 runs)")
      ->delimiter(',')
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--duration", options.timing.seconds, "Measured seconds per row and round")
      ->check(CLI::Range(0.001, 3600.0))
      ->capture_default_str();
  app.add_option("--warmup", options.timing.warmup_seconds,
                 "Seconds per row and round run before measuring")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--rounds", options.rounds,
                 "Rounds; every round runs every row, in alternating order, and the table shows "
                 "medians over rounds")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--bare-busy-poll-us", options.bare_busy_poll_us,
                 "The bare rows' client spins this many microseconds on non-blocking receives "
                 "before each blocking one (0 = block at once, as the project's client does): "
                 "what busy-polling can gain over each transport")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app.add_option("--busy-poll-us", options.busy_poll_us,
                 "The project rows' client spins this many microseconds on non-blocking receives "
                 "before each blocking one (ClientOptions::busy_poll_us; 0 = block at once)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app.add_option("--server-busy-poll-us", options.server_busy_poll_us,
                 "The servers (pong-server --busy-poll-us, the inproc server, the bare echo) spin "
                 "this many microseconds before each blocking receive (0 = block at once)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app.add_option("--security", security,
                 "The tcp and ipc project rows: plain, curve (pong-server with CURVE, keys made "
                 "for the run with pong-keygen's code; the bare rows stay plain)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--metrics", metrics,
                 "The tcp and ipc project rows: off, on (pong-server --metrics, its request path "
                 "counting what the metrics report)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--seed", options.seed, "Seeds the worlds and the random actions")
      ->capture_default_str();
  app.add_option("--pong-server", options.pong_server, "The pong-server binary to start")
      ->capture_default_str();
  app.add_option("--bare-server", bare_server,
                 "The bare echo of the tcp and ipc rows: process (a child, pong-bench-echo, as "
                 "the pong-server of the project's rows is) or thread (a thread of pong-bench: "
                 "its round trips cross no process boundary)")
      ->check(CLI::IsMember({"process", "thread"}))
      ->capture_default_str();
  app.add_option("--bare-echo", options.bare_echo, "The bare echo binary of --bare-server process")
      ->capture_default_str();
  app.add_option("--json", json_path,
                 "Also write the results as JSON to this file ('-' = standard output instead "
                 "of the table)");
  app.add_flag("--quiet", quiet, "No progress lines on standard error");
  CLI11_PARSE(app, argc, argv);
  options.bare_thread = bare_server == "thread";

  if (!ParseAll(transports, "--transports", pong::bench::ParseTransport, options.transports) ||
      !ParseAll(modes, "--modes", pong::bench::ParseMode, options.modes) ||
      !ParseAll(frames, "--frames", pong::bench::ParseFrames, options.frames) ||
      !ParseAll(security, "--security", pong::bench::ParseSecurity, options.security) ||
      !ParseAll(metrics, "--metrics", pong::bench::ParseMetricsMode, options.metrics)) {
    return 2;
  }
  // The in-process server's log lines would interleave with the table.
  spdlog::set_level(spdlog::level::warn);
  auto report = pong::bench::RunBench(options, quiet ? nullptr : stderr);
  if (!report.ok()) {
    fmt::print(stderr, "pong-bench: {}\n", report.status().message());
    return 1;
  }
  const std::string json = pong::bench::ToJson(*report).dump(2) + "\n";
  if (json_path == "-") {
    fmt::print("{}", json);
    return 0;
  }
  pong::bench::PrintTable(*report, stdout);
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << json;
    if (!out) {
      fmt::print(stderr, "pong-bench: cannot write --json '{}'\n", json_path);
      return 1;
    }
  }
  return 0;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-bench: %s\n", e.what());
  return 1;
}
