#pragma once

// Helpers shared by the experiment tests: reading a run's files, and workers that run real
// trials, interleaved on a client of an embedded or separate server.

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "agent/cli/server_pool.h"
#include "agent/experiment/experiment_runner.h"
#include "agent/runtime/interleaved_trial_worker.h"

namespace bootstrap::experiment {

// The whole file, or "" when it cannot be read.
inline std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Options of a run that prints nothing and draws no plot, with `jobs` workers.
inline RunOptions Quiet(int jobs = 1) {
  RunOptions options;
  options.jobs = jobs;
  options.progress = false;
  options.plots = false;
  return options;
}

// Each worker interleaves `batch` trials on its own client of server 0 of `pool`.
inline WorkerFactory InterleavedWorkers(const cli::ServerPool& pool, int batch) {
  return [&pool, batch](int w) -> p2p::Result<std::unique_ptr<runtime::TrialWorker>> {
    auto client = pool.Connect(0, fmt::format("experiment test worker {}", w));
    if (!client.ok()) return client.status();
    runtime::InterleaveOptions interleave;
    interleave.trials = batch;
    return std::unique_ptr<runtime::TrialWorker>(std::make_unique<runtime::InterleavedTrialWorker>(
        runtime::ServerFailover(std::move(client).value()), interleave));
  };
}

}  // namespace bootstrap::experiment
