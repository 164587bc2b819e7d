#pragma once

// ServerProcess: a server of pong-bench's rows as a child process, bound on a free loopback
// port or an ipc:// path: the real pong-server binary (with no frame stream), or the bare echo
// (pong-bench-echo, bench/echo_main.cc), so that the bare rows cross the same process
// boundary as the project's. The child gets SIGTERM when pong-bench exits, however it exits.

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include "pong/common/status.h"

namespace pong::bench {

// A pong-server binary and what its --help says it accepts.
struct PongServerBinary {
  std::string path;
  bool has_threads_flag = false;  // it takes --threads N (server worker threads)
};

// Runs `path --help`. kUnavailable naming the path when it cannot run or does not look like a
// pong-server.
p2p::Result<PongServerBinary> ProbePongServer(const std::string& path);

class ServerProcess {
 public:
  // Starts `binary` bound at `bind` (e.g. tcp://127.0.0.1:*), with --threads `threads` when
  // the binary has the flag and `extra_args` (CURVE keys, busy-poll), and waits up to 10 s for
  // it to listen (its --ready-file).
  static p2p::Result<std::unique_ptr<ServerProcess>> StartPongServer(
      const PongServerBinary& binary, const std::string& bind, int threads,
      const std::vector<std::string>& extra_args = {});
  // Starts the bare echo binary `path` (pong-bench-echo) bound at `bind`, spinning
  // `busy_poll_us` before each blocking receive (0: none), and waits as StartPongServer does.
  static p2p::Result<std::unique_ptr<ServerProcess>> StartEcho(const std::string& path,
                                                               const std::string& bind,
                                                               int busy_poll_us);
  // SIGTERM, then SIGKILL after 5 s.
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  // The request endpoint it bound, wildcard port resolved.
  const std::string& endpoint() const { return endpoint_; }
  // Its process id (for its CPU time, bench/process_cpu.h).
  pid_t pid() const { return pid_; }

 private:
  ServerProcess() = default;
  // Runs `args` (the binary first, then its options, to which --ready-file is added) and waits
  // for its ready file.
  static p2p::Result<std::unique_ptr<ServerProcess>> Launch(std::vector<std::string> args,
                                                            const std::string& bind);
  bool Alive() const;

  pid_t pid_ = -1;
  std::string endpoint_;
  std::string ready_file_;
};

}  // namespace pong::bench
