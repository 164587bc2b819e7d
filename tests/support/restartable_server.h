#pragma once

// RestartableServer: a real pong-server (tests/support/server_process.h) that a test kills
// with kill -9, stops with SIGSTOP, and starts again on the same port, as an operator or a
// supervisor would, for the tests of clients that lose their server. Start failures are
// GoogleTest failures, and running() is then false.

#include <gtest/gtest.h>
#include <signal.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/server_process.h"

namespace pong::testing {

class RestartableServer {
 public:
  // Starts a pong-server with `args` (ServerProcess::Start's) on free loopback ports.
  explicit RestartableServer(std::vector<std::string> args = {}) : args_(std::move(args)) {
    Start(args_);
    if (process_) endpoint_ = process_->endpoint();
  }

  RestartableServer(const RestartableServer&) = delete;
  RestartableServer& operator=(const RestartableServer&) = delete;
  // A stopped server is continued first, so that it can take its SIGTERM.
  ~RestartableServer() {
    if (process_) ::kill(process_->pid(), SIGCONT);
  }

  bool running() const { return process_.has_value(); }
  // The request endpoint, kept across restarts.
  const std::string& endpoint() const { return endpoint_; }
  pid_t pid() const { return process_ ? process_->pid() : -1; }

  // kill -9; returns once the process is gone (its ports are free).
  void KillNine() {
    if (!process_) return;
    ::kill(process_->pid(), SIGKILL);
    process_.reset();
  }
  // A new server with the same arguments on the same request port, after KillNine.
  void Restart() {
    std::vector<std::string> args = args_;
    args.insert(args.end(), {"--bind", endpoint_});
    Start(args);
  }
  // SIGSTOP and SIGCONT: a server that goes silent with its connections open, and comes back.
  void Stop() { ASSERT_EQ(::kill(pid(), SIGSTOP), 0); }
  void Continue() { ASSERT_EQ(::kill(pid(), SIGCONT), 0); }

 private:
  void Start(const std::vector<std::string>& args) {
    auto started = ServerProcess::Start(args);
    EXPECT_TRUE(started.ok()) << started.status().message();
    if (started.ok()) process_.emplace(std::move(started).value());
  }

  std::vector<std::string> args_;
  std::string endpoint_;
  std::optional<ServerProcess> process_;
};

}  // namespace pong::testing
