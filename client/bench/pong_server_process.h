#pragma once

// PongServerProcess: the real pong-server binary as a child of pong-bench, bound on a free
// loopback port or an ipc:// path, with no frame stream. The child gets SIGTERM when
// pong-bench exits, however it exits.

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include "common/status.h"

namespace pong::bench {

// A pong-server binary and what its --help says it accepts.
struct PongServerBinary {
  std::string path;
  bool has_threads_flag = false;  // it takes --threads N (server worker threads)
};

// Runs `path --help`. kUnavailable naming the path when it cannot run or does not look like a
// pong-server.
p2p::Result<PongServerBinary> ProbePongServer(const std::string& path);

class PongServerProcess {
 public:
  // Starts `binary` bound at `bind` (e.g. tcp://127.0.0.1:*), with --threads `threads` when
  // the binary has the flag and `extra_args` (CURVE keys, busy-poll), and waits up to 10 s for
  // it to listen (its --ready-file).
  static p2p::Result<std::unique_ptr<PongServerProcess>> Start(
      const PongServerBinary& binary, const std::string& bind, int threads,
      const std::vector<std::string>& extra_args = {});
  // SIGTERM, then SIGKILL after 5 s.
  ~PongServerProcess();
  PongServerProcess(const PongServerProcess&) = delete;
  PongServerProcess& operator=(const PongServerProcess&) = delete;

  // The request endpoint it bound, wildcard port resolved.
  const std::string& endpoint() const { return endpoint_; }

 private:
  PongServerProcess() = default;
  bool Alive() const;

  pid_t pid_ = -1;
  std::string endpoint_;
  std::string ready_file_;
};

}  // namespace pong::bench
