#pragma once

// How a bootstrap-agent command survives losing its server: the --server-wait flag, and a
// runtime::ServerFailover over the command's ServerPool (its endpoints, CURVE keys and
// timeout), probing with the pool's clients.

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstddef>
#include <string>

#include "agent/cli/server_pool.h"
#include "agent/runtime/server_failover.h"
#include "common/status.h"

namespace bootstrap::cli {

// The default of --server-wait, ReconnectPolicy's: long enough for a supervisor (systemd, a
// container runtime) to restart a server.
inline const double kDefaultServerWaitSeconds =
    std::chrono::duration<double>(runtime::ReconnectPolicy{}.wait).count();

// --server-wait SECONDS into `seconds` (its value when the flag is absent is the default).
void AddServerWaitFlag(CLI::App& command, double& seconds);

// A client of server `first` of `pool` named `client_name`, which after a loss waits up to
// `wait_seconds` for server `first` or, with several, the next ones (0 = a loss is final).
// `pool` must outlive it.
p2p::Result<runtime::ServerFailover> ConnectWithFailover(const ServerPool& pool, size_t first,
                                                         const std::string& client_name,
                                                         double wait_seconds);

}  // namespace bootstrap::cli
