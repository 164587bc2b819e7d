#include "bench/bench_runner.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <tuple>
#include <utility>

#include <zmq.hpp>

#include "bench/bare_driver.h"
#include "bench/bench_keys.h"
#include "bench/echo_server.h"
#include "bench/in_process_server.h"
#include "bench/server_process.h"
#include "bench/step_driver.h"
#include "client/embedding/zmq_context.h"
#include "embedded/embedded_server.h"
#include "pong/client/context.h"

namespace pong::bench {
namespace {

std::array<double, 3> LoadAverage() {
  std::array<double, 3> load{};
  std::ifstream in("/proc/loadavg");
  in >> load[0] >> load[1] >> load[2];
  return load;
}

// The ipc:// socket files of a run, removed when it ends (ZeroMQ leaves a bound one behind).
class IpcFiles {
 public:
  IpcFiles() = default;
  IpcFiles(const IpcFiles&) = delete;
  IpcFiles& operator=(const IpcFiles&) = delete;
  ~IpcFiles() {
    for (const std::filesystem::path& path : paths_) {
      std::error_code ignored;
      std::filesystem::remove(path, ignored);
    }
  }

  // A new endpoint ipc://TMP/pong-bench-PID-NAME.ipc.
  std::string Endpoint(const std::string& name) {
    paths_.push_back(std::filesystem::temp_directory_path() /
                     fmt::format("pong-bench-{}-{}.ipc", getpid(), name));
    return "ipc://" + paths_.back().string();
  }

 private:
  std::vector<std::filesystem::path> paths_;
};

// What a shape's payload sizes depend on: single requests or a batch of k, and the frames.
std::pair<int, Frames> PayloadKey(const RowShape& shape) {
  return {shape.mode == Mode::kBatch ? shape.k : 0, shape.frames};
}

// Every server the rows need, started once for the whole run.
class Servers {
 public:
  p2p::Status Start(const std::vector<BenchRow>& rows, const PongServerBinary* binary,
                    const BenchOptions& options) {
    if (std::any_of(rows.begin(), rows.end(), [](const BenchRow& r) { return r.curve; })) {
      auto keys = BenchKeys::Create();
      if (!keys.ok()) return keys.status();
      keys_ = std::move(*keys);
    }
    const int spin = options.server_busy_poll_us;
    auto in_process = InProcessServer::Start(inproc_context_, spin);
    if (!in_process.ok()) return in_process.status();
    in_process_ = std::move(*in_process);
    for (const BenchRow& row : rows) {
      const Transport t = BareTransport(row.shape.transport);
      if (row.bare() && !echo_endpoints_.contains(t)) {
        const std::string bind = t == Transport::kTcp   ? "tcp://127.0.0.1:*"
                                 : t == Transport::kIpc ? ipc_files_.Endpoint("echo")
                                                        : "inproc://pong-bench-echo";
        if (t != Transport::kInproc && !options.bare_thread) {
          auto echo = ServerProcess::StartEcho(options.bare_echo, bind, spin);
          if (!echo.ok()) return echo.status();
          echo_endpoints_[t] = (*echo)->endpoint();
          echo_pids_[t] = (*echo)->pid();
          echo_processes_.push_back(std::move(*echo));
        } else {
          auto echo = EchoServer::Start(
              t == Transport::kInproc ? inproc_context_.native().zmq : echo_context_, bind, spin);
          if (!echo.ok()) return echo.status();
          echo_endpoints_[t] = (*echo)->endpoint();
          echo_threads_.push_back(std::move(*echo));
        }
      }
      if (!row.bare() && row.shape.transport == Transport::kEmbedded && !embedded_) {
        auto embedded = server::EmbeddedServer::Start(inproc_context_);
        if (!embedded.ok()) return embedded.status();
        embedded_.emplace(std::move(*embedded));
      }
      if (!row.bare() && !InProcess(t) && !pong_.contains(PongKey(row))) {
        const int threads = *row.server_threads;
        const std::string bind =
            t == Transport::kTcp ? "tcp://127.0.0.1:*"
                                 : ipc_files_.Endpoint(fmt::format("server-{}{}{}", threads,
                                                                   row.curve ? "-curve" : "",
                                                                   row.metrics ? "-metrics" : ""));
        std::vector<std::string> args;
        if (row.curve) args = keys_->ServerArgs();
        if (spin > 0) args.insert(args.end(), {"--busy-poll-us", std::to_string(spin)});
        if (row.metrics) args.insert(args.end(), {"--metrics", "127.0.0.1:0"});
        auto server = ServerProcess::StartPongServer(*binary, bind, threads, args);
        if (!server.ok()) return server.status();
        pong_[PongKey(row)] = std::move(*server);
      }
    }
    return {};
  }

  p2p::Result<RowFigures> Run(const BenchRow& row, const PayloadSizes& sizes,
                              const BenchOptions& options) {
    const Transport t = BareTransport(row.shape.transport);
    if (row.bare()) {
      zmq::context_t* shared = t == Transport::kInproc ? &inproc_context_.native().zmq : nullptr;
      const auto pid = echo_pids_.find(t);
      return RunBareRow(shared, echo_endpoints_.at(t), row.shape, sizes, options.timing,
                        options.bare_busy_poll_us, pid == echo_pids_.end() ? 0 : pid->second);
    }
    StepTarget target = Target(row);
    target.busy_poll_us = options.busy_poll_us;
    return RunStepRow(target, row.shape, options.timing, options.seed);
  }

  // The in-process server, which every shape's payload sizes are measured against.
  StepTarget InProcessTarget() const {
    return {.endpoint = in_process_->endpoint(), .context = inproc_context_};
  }

 private:
  StepTarget Target(const BenchRow& row) const {
    if (row.shape.transport == Transport::kInproc) return InProcessTarget();
    if (row.shape.transport == Transport::kEmbedded) {
      return {.endpoint = embedded_->endpoint(), .context = embedded_->context()};
    }
    const ServerProcess& server = *pong_.at(PongKey(row));
    StepTarget target{
        .endpoint = server.endpoint(), .context = std::nullopt, .server_pid = server.pid()};
    if (row.curve) {
      target.server_public_key = keys_->server_public_key();
      target.client_secret_key = keys_->client_secret_key();
    }
    return target;
  }

  // A pong-server child serves the rows of one transport, thread count, security and metrics.
  static std::tuple<Transport, int, bool, bool> PongKey(const BenchRow& row) {
    return {row.shape.transport, *row.server_threads, row.curve, row.metrics};
  }

  IpcFiles ipc_files_;  // first, so that the files go after every server
  client::Context inproc_context_;
  zmq::context_t echo_context_{1};
  std::unique_ptr<InProcessServer> in_process_;
  std::optional<server::EmbeddedServer> embedded_;
  std::map<Transport, std::string> echo_endpoints_;
  std::map<Transport, pid_t> echo_pids_;  // the echo processes (none for echo threads)
  std::vector<std::unique_ptr<EchoServer>> echo_threads_;
  std::vector<std::unique_ptr<ServerProcess>> echo_processes_;
  std::unique_ptr<BenchKeys> keys_;  // CURVE rows only; before the servers that read its files
  std::map<std::tuple<Transport, int, bool, bool>, std::unique_ptr<ServerProcess>> pong_;
};

}  // namespace

p2p::Result<BenchReport> RunBench(const BenchOptions& options, std::FILE* progress) {
  BenchReport report;
  report.options = options;
  std::vector<BenchRow> rows =
      PlanRows(options.transports, options.modes, options.batch_sizes, options.depth,
               options.frames, options.threads, options.security, options.metrics);
  const bool needs_binary = std::any_of(rows.begin(), rows.end(), [](const BenchRow& r) {
    return !r.bare() && !InProcess(r.shape.transport);
  });
  std::optional<PongServerBinary> binary;
  if (needs_binary) {
    auto probed = ProbePongServer(options.pong_server);
    if (!probed.ok()) return probed.status();
    binary = *probed;
    report.threads_flag = binary->has_threads_flag;
  }
  if (binary && !binary->has_threads_flag) {
    const auto multi = [](const BenchRow& r) {
      return !r.bare() && !InProcess(r.shape.transport) && *r.server_threads != 1;
    };
    if (std::any_of(rows.begin(), rows.end(), multi)) {
      report.notes.push_back(fmt::format(
          "{} has no --threads flag: it serves with one thread, so only the threads-1 rows ran",
          binary->path));
      rows.erase(std::remove_if(rows.begin(), rows.end(), multi), rows.end());
    }
  }

  Servers servers;
  if (auto s = servers.Start(rows, binary ? &*binary : nullptr, options); !s.ok()) return s;
  std::map<std::pair<int, Frames>, PayloadSizes> sizes;
  for (const BenchRow& row : rows) {
    const auto key = PayloadKey(row.shape);
    if (sizes.contains(key)) continue;
    auto measured = MeasurePayloadSizes(servers.InProcessTarget(), row.shape, options.seed);
    if (!measured.ok()) {
      return p2p::Status(measured.status().code(),
                         fmt::format("measuring the payloads of {}: {}", Describe(row),
                                     measured.status().message()));
    }
    sizes[key] = *measured;
  }

  for (const BenchRow& row : rows) {
    report.results.push_back(
        {.row = row, .sizes = sizes.at(PayloadKey(row.shape)), .rounds = {}, .bare_rounds = {}});
  }
  report.load_before = LoadAverage();
  for (int round = 0; round < options.rounds; ++round) {
    if (progress != nullptr) {
      fmt::print(progress, "pong-bench: round {} of {}, {} rows\n", round + 1, options.rounds,
                 rows.size());
      std::fflush(progress);
    }
    for (size_t n = 0; n < rows.size(); ++n) {
      const size_t i = round % 2 == 0 ? n : rows.size() - 1 - n;
      RowResult& result = report.results[i];
      auto figures = servers.Run(result.row, result.sizes, options);
      if (!figures.ok()) {
        return p2p::Status(figures.status().code(), fmt::format("row {}: {}", Describe(result.row),
                                                                figures.status().message()));
      }
      result.rounds.push_back(*figures);
    }
  }
  report.load_after = LoadAverage();

  // Each project row is paired with the bare row of its shape, round by round.
  for (RowResult& result : report.results) {
    if (result.row.bare()) continue;
    const auto bare = std::find_if(
        report.results.begin(), report.results.end(),
        [&](const RowResult& r) { return r.row.bare() && r.row.shape == result.row.shape; });
    result.bare_rounds = bare->rounds;
  }
  return report;
}

}  // namespace pong::bench
