// Networked tests of trials that lose their server, against the real pong-server binary: what
// counts as a loss (LostServer), ServerFailover's wait and its move to the next server, and
// an interleaved worker whose server is killed with kill -9 mid-run: every trial in flight
// runs again from its spec and ends with exactly the result of an undisturbed run.

#include <signal.h>

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "agent/runtime/interleaved_trial_worker.h"
#include "agent/runtime/server_failover.h"
#include "agent/runtime/trial.h"
#include "client/client.h"
#include "tests/support/test_client.h"
#include "tests/support/trial_spec.h"

namespace bootstrap::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using pong::testing::ServerProcess;

// The clients' timeout: short, so that a lost server shows quickly.
constexpr int kTimeoutMs = 1000;

using bootstrap::testing::Spec;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// kill -9 of the server; returns once it is gone (its ports are free).
void KillNine(std::optional<ServerProcess>& server) {
  ::kill(server->pid(), SIGKILL);
  server.reset();
}

// Starts a server on `endpoint`'s port (e.g. the one a killed server had) into `server`.
void StartOn(std::optional<ServerProcess>& server, const std::string& endpoint) {
  auto started = ServerProcess::Start({"--bind", endpoint});
  EXPECT_TRUE(started.ok()) << started.status().message();
  if (started.ok()) server.emplace(std::move(started).value());
}

// Connects to endpoints[i] with the tests' timeout, or the probe's.
ConnectToServer ConnectTo(std::vector<std::string> endpoints) {
  return [endpoints](size_t i, std::optional<int> timeout_ms) {
    pong::client::ClientOptions options;
    options.timeout_ms = timeout_ms.value_or(kTimeoutMs);
    options.client_name = "server_loss_test";
    return pong::client::Client::Connect(endpoints.at(i), options);
  };
}

ServerFailover Failover(const std::vector<std::string>& endpoints, std::chrono::milliseconds wait) {
  ReconnectPolicy policy;
  policy.wait = wait;
  auto failover = ServerFailover::Connect(endpoints, 0, ConnectTo(endpoints), policy);
  EXPECT_TRUE(failover.ok()) << failover.status().message();
  return std::move(failover).value();
}

// Lock-step steps on `client` that call `before` once, just before call number `at`.
class InterruptedChannel final : public StepChannel {
 public:
  InterruptedChannel(pong::client::Client& client, int at, std::function<void()> before)
      : steps_(client), at_(at), before_(std::move(before)) {}
  p2p::Status Reset(uint64_t world_id, std::optional<uint64_t> seed,
                    pong::client::Observation& out) override {
    Count();
    return steps_.Reset(world_id, seed, out);
  }
  p2p::Status Step(uint64_t world_id, pong::client::Action action,
                   pong::client::Observation& out) override {
    Count();
    return steps_.Step(world_id, action, out);
  }

 private:
  void Count() {
    if (++calls_ == at_) before_();
  }
  LockStepChannel steps_;
  int at_;
  std::function<void()> before_;
  int calls_ = 0;
};

TEST(ServerLoss, AWorldTheServerNoLongerHasIsALossOfTheServer) {
  auto server = pong::testing::StartServer();
  auto client = pong::testing::Connect(server);
  // The trial's world goes away behind its back, as in a server restarted between two calls.
  InterruptedChannel steps(client, 100, [&client] {
    auto worlds = client.ListWorlds();
    ASSERT_TRUE(worlds.ok() && worlds->worlds_size() == 1);
    ASSERT_TRUE(client.CloseWorld(worlds->worlds(0).world_id()).ok());
  });
  auto result = RunTrial(client, steps, Spec(AgentKind::kFull, 1, 1));
  ASSERT_FALSE(result.ok());
  EXPECT_TRUE(LostServer(result.status())) << result.status().message();
  EXPECT_NE(result.status().message().find("no longer has world"), std::string::npos)
      << result.status().message();
}

TEST(ServerLoss, ATrialsOwnErrorIsNotALoss) {
  auto server = pong::testing::StartServer();
  auto client = pong::testing::Connect(server);
  TrialSpec spec = Spec(AgentKind::kSingleVariable, 2, 1);
  spec.variable = learning::Variable::Diff("y_q", "y_p");
  auto result = RunTrial(client, spec);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), p2p::StatusCode::kNotFound);
  EXPECT_FALSE(LostServer(result.status()));
}

TEST(ServerLoss, AKilledServerIsALossReportedAfterOneTimeout) {
  std::optional<ServerProcess> server;
  StartOn(server, "tcp://127.0.0.1:*");
  ASSERT_TRUE(server);
  constexpr int kLongTimeoutMs = 2 * kTimeoutMs;  // a margin for a loaded machine
  auto client = pong::testing::Connect(*server, kLongTimeoutMs);
  Clock::time_point killed;
  InterruptedChannel steps(client, 500, [&] {
    KillNine(server);
    killed = Clock::now();
  });
  auto result = RunTrial(client, steps, Spec(AgentKind::kFull, 2, 1));
  ASSERT_FALSE(result.ok());
  EXPECT_TRUE(LostServer(result.status())) << result.status().message();
  // One timeout for the step that got no reply, and no second one to close the world.
  EXPECT_LT(SecondsSince(killed), 1.75 * kLongTimeoutMs / 1000.0);
}

TEST(ServerFailover, WithoutAWaitALossIsFinalAtOnce) {
  auto server = pong::testing::StartServer();
  ServerFailover single(pong::testing::Connect(server));
  EXPECT_FALSE(single.waits());
  const Clock::time_point start = Clock::now();
  const p2p::Status s = single.Reconnect({});
  EXPECT_EQ(s.code(), p2p::StatusCode::kUnavailable);
  EXPECT_LT(SecondsSince(start), 0.1);
  EXPECT_FALSE(Failover({server.endpoint()}, std::chrono::milliseconds(0)).waits());
}

TEST(ServerFailover, GivesUpAfterItsWaitNamingTheServers) {
  std::optional<ServerProcess> server;
  StartOn(server, "tcp://127.0.0.1:*");
  ASSERT_TRUE(server);
  const std::string endpoint = server->endpoint();
  ServerFailover failover = Failover({endpoint}, std::chrono::milliseconds(800));
  KillNine(server);
  std::vector<std::string> lines;
  const Clock::time_point start = Clock::now();
  const p2p::Status s = failover.Reconnect([&lines](const std::string& l) { lines.push_back(l); });
  const double waited = SecondsSince(start);
  EXPECT_EQ(s.code(), p2p::StatusCode::kUnavailable);
  EXPECT_NE(s.message().find(endpoint), std::string::npos) << s.message();
  EXPECT_GE(waited, 0.8);
  EXPECT_LT(waited, 2.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("waiting up to"), std::string::npos) << lines[0];
}

TEST(ServerFailover, WaitsForAServerRestartedOnTheSamePort) {
  std::optional<ServerProcess> server;
  StartOn(server, "tcp://127.0.0.1:*");
  ASSERT_TRUE(server);
  const std::string endpoint = server->endpoint();
  ServerFailover failover = Failover({endpoint}, std::chrono::seconds(30));
  KillNine(server);
  std::optional<ServerProcess> restarted;
  std::thread restart([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    StartOn(restarted, endpoint);
  });
  const Clock::time_point start = Clock::now();
  const p2p::Status s = failover.Reconnect({});
  const double waited = SecondsSince(start);
  restart.join();
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_GE(waited, 1.5);
  EXPECT_LT(waited, 10.0);  // well within the wait: the probes keep coming
  EXPECT_EQ(failover.endpoint(), endpoint);
  EXPECT_TRUE(failover.client().ListWorlds().ok());
}

TEST(ServerFailover, MovesToTheNextServerThatAnswers) {
  std::optional<ServerProcess> first;
  StartOn(first, "tcp://127.0.0.1:*");
  std::optional<ServerProcess> second;
  StartOn(second, "tcp://127.0.0.1:*");
  ASSERT_TRUE(first && second);
  const std::string next = second->endpoint();
  ServerFailover failover = Failover({first->endpoint(), next}, std::chrono::seconds(30));
  KillNine(first);
  std::vector<std::string> lines;
  const p2p::Status s = failover.Reconnect([&lines](const std::string& l) { lines.push_back(l); });
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(failover.endpoint(), next);
  EXPECT_TRUE(failover.client().ListWorlds().ok());
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[1].find("server " + next + " answers"), std::string::npos) << lines[1];
}

// Trials interleaved on one worker whose server is killed with kill -9 when the first trial
// has finished, the others in flight, and started again on the same port after
// `restart_after` (0: at once, so the worker's next tick reaches a server without its worlds;
// later: the tick times out first).
class KilledServer : public ::testing::TestWithParam<int> {};

TEST_P(KilledServer, TheTrialsInFlightRunAgainAndEndAsIfUndisturbed) {
  const std::vector<TrialSpec> specs = {
      Spec(AgentKind::kRandom, 2, 4), Spec(AgentKind::kFull, 2, 2),
      Spec(AgentKind::kLeaveOneOut, 2, 6), Spec(AgentKind::kTileDerived, 2, 5),
      Spec(AgentKind::kQualDerived, 2, 7)};
  std::optional<ServerProcess> server;
  StartOn(server, "tcp://127.0.0.1:*");
  ASSERT_TRUE(server);
  const std::string endpoint = server->endpoint();
  std::vector<TrialResult> undisturbed;
  {
    auto client = pong::testing::Connect(*server);
    for (const TrialSpec& spec : specs) {
      auto result = RunTrial(client, spec);
      ASSERT_TRUE(result.ok()) << result.status().message();
      undisturbed.push_back(std::move(result).value());
    }
  }

  InterleaveOptions options;
  options.trials = 4;
  InterleavedTrialWorker worker(Failover({endpoint}, std::chrono::seconds(60)), options);
  std::vector<std::optional<p2p::Result<TrialResult>>> results(specs.size());
  std::thread restart;
  std::optional<ServerProcess> restarted;
  size_t next = 0;
  std::vector<std::string> lines;
  worker.Run(
      [&]() -> std::optional<TrialTask> {
        if (next == specs.size()) return std::nullopt;
        const size_t i = next++;
        return TrialTask{specs[i],
                         [&, i](p2p::Result<TrialResult> result) {
                           if (server) {  // the first trial to finish: the others are in flight
                             KillNine(server);
                             restart = std::thread([&] {
                               std::this_thread::sleep_for(std::chrono::milliseconds(GetParam()));
                               StartOn(restarted, endpoint);
                             });
                           }
                           results[i].emplace(std::move(result));
                         },
                         fmt::format("trial {}", i)};
      },
      {}, [&lines](const std::string& line) { lines.push_back(line); });
  ASSERT_TRUE(restart.joinable()) << "no trial finished";
  restart.join();
  for (size_t i = 0; i < specs.size(); ++i) {
    SCOPED_TRACE(fmt::format("trial {}", i));
    ASSERT_TRUE(results[i].has_value());
    ASSERT_TRUE(results[i]->ok()) << results[i]->status().message();
    EXPECT_EQ((*results[i])->episodes, undisturbed[i].episodes);
    EXPECT_EQ((*results[i])->refinement.has_value(), undisturbed[i].refinement.has_value());
  }
  // Trials 1 to 3 were in flight, and trial 4 took the first one's place in the same tick.
  EXPECT_EQ(worker.reruns(), 4);
  int lost = 0;
  int reruns = 0;
  for (const std::string& line : lines) {
    lost += line.starts_with("server lost: trial ") ? 1 : 0;
    reruns += line.starts_with("rerun: trial ") ? 1 : 0;
  }
  EXPECT_EQ(lost, 4);
  EXPECT_EQ(reruns, 4);
}

INSTANTIATE_TEST_SUITE_P(RestartedAfter, KilledServer, ::testing::Values(0, 2000),
                         [](const ::testing::TestParamInfo<int>& after) {
                           return fmt::format("{}ms", after.param);
                         });

TEST(KilledServerForGood, TheTrialsInFlightFailWithTheLossAfterTheWait) {
  std::optional<ServerProcess> server;
  StartOn(server, "tcp://127.0.0.1:*");
  ASSERT_TRUE(server);
  InterleaveOptions options;
  options.trials = 3;
  InterleavedTrialWorker worker(Failover({server->endpoint()}, std::chrono::milliseconds(500)),
                                options);
  const std::vector<TrialSpec> specs = {Spec(AgentKind::kRandom, 1, 1),
                                        Spec(AgentKind::kFull, 3, 2), Spec(AgentKind::kFull, 3, 3),
                                        Spec(AgentKind::kFull, 3, 4)};
  std::vector<std::optional<p2p::Result<TrialResult>>> results(specs.size());
  size_t next = 0;
  worker.Run(
      [&]() -> std::optional<TrialTask> {
        if (next == specs.size()) return std::nullopt;
        const size_t i = next++;
        return TrialTask{specs[i],
                         [&, i](p2p::Result<TrialResult> result) {
                           if (server) KillNine(server);
                           results[i].emplace(std::move(result));
                         },
                         fmt::format("trial {}", i)};
      },
      {}, {});
  ASSERT_TRUE(results[0] && results[0]->ok());
  // Trials 1 and 2 were in flight and trial 3 had just started; the worker took no more.
  for (size_t i = 1; i < specs.size(); ++i) {
    SCOPED_TRACE(fmt::format("trial {}", i));
    ASSERT_TRUE(results[i].has_value());
    ASSERT_FALSE(results[i]->ok());
    EXPECT_TRUE(LostServer(results[i]->status()));
    EXPECT_NE(results[i]->status().message().find("no server answered within"), std::string::npos)
        << results[i]->status().message();
  }
  EXPECT_EQ(worker.reruns(), 0);
}

}  // namespace
}  // namespace bootstrap::runtime
