#pragma once

// Starts the real pong-server binary as a child process on free loopback ports, for
// networked tests. The server binds tcp://127.0.0.1:* (ephemeral ports) and reports the
// ports it got through --ready-file; Start() waits for that file. The destructor sends
// SIGTERM and waits (SIGKILL after 5 s).

#include <sys/types.h>

#include <string>
#include <vector>

#include "pong/common/status.h"

namespace pong::testing {

class ServerProcess {
 public:
  // `extra_args` are appended to the server's command line (e.g. {"--ground-truth"}); the
  // server binds free loopback ports unless they hold a --bind or --stream (e.g. the port of a
  // server killed before, to restart it there) and logs at warn unless they hold a
  // --log-level. A non-empty `stderr_path` receives the
  // server's standard error, and a non-empty `stdout_path` its standard output, where it logs
  // (otherwise they are the test's).
  static p2p::Result<ServerProcess> Start(const std::vector<std::string>& extra_args = {},
                                          const std::string& stderr_path = "",
                                          const std::string& stdout_path = "");
  ServerProcess(ServerProcess&& other) noexcept;
  ServerProcess& operator=(ServerProcess&&) = delete;
  ~ServerProcess();

  const std::string& endpoint() const { return endpoint_; }       // request socket
  const std::string& stream_endpoint() const { return stream_; }  // PUB stream
  pid_t pid() const { return pid_; }
  // True while the child has not exited.
  bool Alive() const;

 private:
  ServerProcess() = default;
  pid_t pid_ = -1;
  std::string endpoint_;
  std::string stream_;
  std::string ready_file_;
};

}  // namespace pong::testing
