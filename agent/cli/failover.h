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
#include "pong/common/status.h"

namespace bootstrap::cli {

// The default of --server-wait, ReconnectPolicy's: long enough for a supervisor (systemd, a
// container runtime) to restart a server.
inline const double kDefaultServerWaitSeconds =
    std::chrono::duration<double>(runtime::ReconnectPolicy{}.wait).count();

// --server-wait SECONDS into `seconds` (its value when the flag is absent is the default).
void AddServerWaitFlag(CLI::App& command, double& seconds);

// What a new connection makes of a server that does not answer it: an error at once (a
// command's first contact, so that a wrong --server shows at once), or a lost server to wait
// for as after a loss (once the command has reached its servers).
enum class AbsentServer { kFail, kWait };

// A client of server `first` of `pool` named `client_name`, which after a loss waits up to
// `wait_seconds` for server `first` or, with several, the next ones (0 = a loss is final);
// with AbsentServer::kWait the first connection waits so too, its lines on `log`. `pool` must
// outlive it.
p2p::Result<runtime::ServerFailover> ConnectWithFailover(const ServerPool& pool, size_t first,
                                                         const std::string& client_name,
                                                         double wait_seconds,
                                                         AbsentServer absent = AbsentServer::kFail,
                                                         const runtime::ServerLog& log = {});

// A log of a command's server lines on standard error, one whole line per call from any thread,
// above the progress bar when one is drawn there (experiment::PrintLine).
runtime::ServerLog StderrServerLog();

}  // namespace bootstrap::cli
