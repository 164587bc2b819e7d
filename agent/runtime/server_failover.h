#pragma once

// ServerFailover: a worker's connection to one of the servers of a run, which outlives the
// server it is on. After a loss (a trial's LostServer error, trial.h) Reconnect waits for a
// server: it probes each endpoint in turn with a handshake, starting with the one just lost
// and then the next ones, the probes one backoff step apart (first_delay doubling up to
// max_delay), each probe waiting up to its step for the reply; the first server that answers
// gets a new client. The whole wait is bounded by ReconnectPolicy::wait (0 = fail at once).
// The clock only decides when and where a trial runs, never its result.
//
// RunWithFailover does the same for the steps around the trials (reading the world config, a
// probe world, a survey record): pure functions of their inputs like a trial, run again from
// the start on the server that answers after a loss.
//
// Move-only; not thread-safe: one per worker.

#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pong/client/client.h"
#include "pong/common/status.h"

namespace bootstrap::runtime {

// One line for a person about a run's servers (a loss, a wait, a rerun); no newline.
using ServerLog = std::function<void(const std::string& line)>;

struct ReconnectPolicy {
  // The longest total wait for a server after a loss; 0 = a loss is final at once.
  std::chrono::milliseconds wait = std::chrono::minutes(5);
  // The first probes' spacing, doubling after each round over the endpoints up to max_delay.
  std::chrono::milliseconds first_delay = std::chrono::milliseconds(100);
  std::chrono::milliseconds max_delay = std::chrono::seconds(5);
  // A trial lost with its server more often than this (a server that dies on it each time)
  // fails with its last loss instead of running again.
  int max_reruns = 5;
};

// A new client of server `server` (an index into the endpoints), its calls timing out after
// `timeout_ms` (a probe's) or after the run's timeout when nullopt.
using ConnectToServer =
    std::function<p2p::Result<pong::client::Client>(size_t server, std::optional<int> timeout_ms)>;

class ServerFailover {
 public:
  // Only `client`: no other server, and a loss is final (Reconnect fails at once).
  explicit ServerFailover(pong::client::Client client);
  // Connects to server `first` of `endpoints` through `connect`, with no wait: its error
  // when it does not answer (kUnavailable naming it).
  static p2p::Result<ServerFailover> Connect(std::vector<std::string> endpoints, size_t first,
                                             ConnectToServer connect, ReconnectPolicy policy);
  // As Connect, but when server `first` does not answer (kUnavailable) it waits for it or the
  // next ones as Reconnect does, logging on `log` (may be empty): for a connection made after
  // the run has reached its servers once, where an absent server is a lost one.
  static p2p::Result<ServerFailover> ConnectOrWait(std::vector<std::string> endpoints, size_t first,
                                                   ConnectToServer connect, ReconnectPolicy policy,
                                                   const ServerLog& log);
  ServerFailover(ServerFailover&&) noexcept;
  ServerFailover& operator=(ServerFailover&&) noexcept;
  ~ServerFailover();

  // The client of the current server (replaced by each successful Reconnect).
  pong::client::Client& client() { return client_; }
  const std::string& endpoint() const { return client_.endpoint(); }
  // Whether Reconnect waits at all: false for the single-client form and a zero wait, where
  // a loss is final.
  bool waits() const;
  const ReconnectPolicy& policy() const { return policy_; }

  // After the current server was lost: waits for a server as above, logging the wait and the
  // server that answered on `log` (may be empty). OK: client() is now a new client of it.
  // kUnavailable naming every endpoint when none answered within the policy's wait, or at
  // once when !waits().
  p2p::Status Reconnect(const ServerLog& log);

 private:
  ServerFailover(std::vector<std::string> endpoints, size_t current, ConnectToServer connect,
                 ReconnectPolicy policy, pong::client::Client client);
  // The wait of Reconnect, from server `from` on: the server that answered and its new client.
  static p2p::Result<std::pair<size_t, pong::client::Client>> WaitForServer(
      const std::vector<std::string>& endpoints, size_t from, const ConnectToServer& connect,
      const ReconnectPolicy& policy, const ServerLog& log);

  std::vector<std::string> endpoints_;
  size_t current_ = 0;
  ConnectToServer connect_;  // empty: the single-client form
  ReconnectPolicy policy_;
  pong::client::Client client_;
};

// Runs `step` on `servers`' client. When it fails with a loss of the server (LostServer,
// trial.h), logs "server lost: <what> on <endpoint>: <why>", waits for a server (Reconnect)
// and, once one answers, logs "rerun: <what> on <endpoint>" and runs `step` again from the
// start there, at most policy().max_reruns times. `step`'s own errors, and the loss when no
// server answers (or !servers.waits()), come back at once.
p2p::Status RunWithFailover(ServerFailover& servers, const std::string& what,
                            const std::function<p2p::Status(pong::client::Client&)>& step,
                            const ServerLog& log);

}  // namespace bootstrap::runtime
