// pong-bench-echo: the bare echo (bench/echo_server.h) as a process of its own, which
// pong-bench starts for its tcp and ipc bare rows, so that their round trips cross the same
// process boundary as the project's rows to their pong-server child. See bench/README.md.

#include <fmt/format.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include <zmq.hpp>

#include "bench/echo_server.h"
#include "server/ready_file.h"

int main(int argc, char** argv) try {
  std::string bind = "tcp://127.0.0.1:*";
  std::string ready_file;
  int busy_poll_us = 0;
  CLI::App app{
      "pong-bench-echo: a bare ZeroMQ ROUTER echo (each request names its reply's size), the "
      "limit pong-bench compares the project's Step with"};
  app.add_option("--bind", bind, "Endpoint to bind; tcp://127.0.0.1:* picks a free port")
      ->capture_default_str();
  app.add_option("--ready-file", ready_file,
                 "Once listening, write {\"endpoint\", \"pid\"} as JSON to this file");
  app.add_option("--busy-poll-us", busy_poll_us,
                 "Spin this many microseconds on non-blocking receives before each blocking one "
                 "(0 = block at once)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  // Blocked before ZeroMQ starts its threads, which inherit the mask: only sigwait takes them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  zmq::context_t context(1);
  auto server = pong::bench::EchoServer::Start(context, bind, busy_poll_us);
  if (!server.ok()) {
    fmt::print(stderr, "pong-bench-echo: {}\n", server.status().message());
    return 1;
  }
  if (!ready_file.empty() &&
      !pong::server::WriteReadyFile(
          ready_file,
          nlohmann::json{{"endpoint", (*server)->endpoint()}, {"pid", getpid()}}.dump() + "\n")) {
    fmt::print(stderr,
               "pong-bench-echo: cannot write --ready-file '{}'; check the directory exists and "
               "is writable\n",
               ready_file);
    return 1;
  }
  int signal = 0;
  sigwait(&stop_signals, &signal);
  return 0;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-bench-echo: %s\n", e.what());
  return 1;
}
