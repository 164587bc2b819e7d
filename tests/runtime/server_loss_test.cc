// Networked tests of trials that lose their server, against the real pong-server binary: what
// counts as a loss (LostServer), ServerFailover's wait and its move to the next server, a
// step around the trials run again by RunWithFailover, and an interleaved worker whose server
// is killed with kill -9 mid-run: every trial in flight runs again from its spec and ends with
// exactly the result of an undisturbed run.

#include <signal.h>

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "agent/perception/learning_period.h"
#include "agent/runtime/client_world.h"
#include "agent/runtime/interleaved_trial_worker.h"
#include "agent/runtime/server_failover.h"
#include "agent/runtime/trial.h"
#include "agent/runtime/world_channel.h"
#include "pong/client/client.h"
#include "pong/common/rng.h"
#include "tests/support/restartable_server.h"
#include "tests/support/test_client.h"
#include "tests/support/trial_spec.h"

namespace bootstrap::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using pong::testing::RestartableServer;

// The clients' timeout: short, so that a lost server shows quickly.
constexpr int kTimeoutMs = 1000;
// A hang guard for a wait that should end well before it.
constexpr std::chrono::seconds kHangGuard(60);

using bootstrap::testing::Spec;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Connects to endpoints[i] with the tests' timeout, or the probe's, counting the attempts in
// `attempts` when set.
ConnectToServer ConnectTo(std::vector<std::string> endpoints, int* attempts = nullptr) {
  return [endpoints = std::move(endpoints), attempts](size_t i, std::optional<int> timeout_ms) {
    if (attempts != nullptr) ++*attempts;
    pong::client::ClientOptions options;
    options.timeout_ms = timeout_ms.value_or(kTimeoutMs);
    options.client_name = "server_loss_test";
    return pong::client::Client::Connect(endpoints.at(i), options);
  };
}

ServerFailover Failover(const std::vector<std::string>& endpoints, std::chrono::milliseconds wait,
                        int* attempts = nullptr) {
  ReconnectPolicy policy;
  policy.wait = wait;
  auto failover = ServerFailover::Connect(endpoints, 0, ConnectTo(endpoints, attempts), policy);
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

TEST(ServerLoss, ASilentServerIsALossAndTheTrialLeavesItsWorldUnclosed) {
  // A long grace: the world outlives the trial's connection, so only a CloseWorld closes it.
  RestartableServer server({"--disconnect-grace", "60"});
  ASSERT_TRUE(server.running());
  auto client = pong::testing::Connect(server.endpoint(), kTimeoutMs);
  InterruptedChannel steps(client, 500, [&server] { server.Stop(); });
  auto result = RunTrial(client, steps, Spec(AgentKind::kFull, 2, 1));
  ASSERT_FALSE(result.ok());
  EXPECT_TRUE(LostServer(result.status())) << result.status().message();
  // Continued, the server answers what reached it: a CloseWorld sent after the loss would
  // close the world now, and waiting for its reply would have cost the trial a second timeout.
  server.Continue();
  auto observer = pong::testing::Connect(server.endpoint());
  auto worlds = observer.ListWorlds(/*all_clients=*/true);
  ASSERT_TRUE(worlds.ok()) << worlds.status().message();
  EXPECT_EQ(worlds->worlds_size(), 1) << "the trial closed its world after losing the server";
}

TEST(ServerFailover, WithoutAWaitALossIsFinalAtOnce) {
  auto server = pong::testing::StartServer();
  ServerFailover single(pong::testing::Connect(server));
  EXPECT_FALSE(single.waits());
  EXPECT_EQ(single.Reconnect({}).code(), p2p::StatusCode::kUnavailable);
  int attempts = 0;
  ServerFailover no_wait = Failover({server.endpoint()}, std::chrono::milliseconds(0), &attempts);
  EXPECT_FALSE(no_wait.waits());
  attempts = 0;
  EXPECT_EQ(no_wait.Reconnect({}).code(), p2p::StatusCode::kUnavailable);
  EXPECT_EQ(attempts, 0) << "a server was probed";
}

TEST(ServerFailover, GivesUpAfterItsWaitNamingTheServers) {
  RestartableServer server;
  ASSERT_TRUE(server.running());
  int attempts = 0;
  ServerFailover failover =
      Failover({server.endpoint()}, std::chrono::milliseconds(800), &attempts);
  server.KillNine();
  attempts = 0;
  std::vector<std::string> lines;
  const Clock::time_point start = Clock::now();
  const p2p::Status s = failover.Reconnect([&lines](const std::string& l) { lines.push_back(l); });
  EXPECT_EQ(s.code(), p2p::StatusCode::kUnavailable);
  EXPECT_NE(s.message().find(server.endpoint()), std::string::npos) << s.message();
  EXPECT_GE(SecondsSince(start), 0.8) << "gave up before its wait";
  EXPECT_GE(attempts, 2) << "probed once and gave up";
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("waiting up to"), std::string::npos) << lines[0];
}

TEST(ServerFailover, WaitsForAServerRestartedOnTheSamePort) {
  RestartableServer server;
  ASSERT_TRUE(server.running());
  int attempts = 0;
  ServerFailover failover = Failover({server.endpoint()}, kHangGuard, &attempts);
  server.KillNine();
  attempts = 0;
  std::thread restart([&server] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    server.Restart();
  });
  const Clock::time_point start = Clock::now();
  const p2p::Status s = failover.Reconnect({});
  const double waited = SecondsSince(start);
  restart.join();
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_GE(waited, 1.5);
  EXPECT_GE(attempts, 2) << "the first probe cannot have reached the restarted server";
  EXPECT_EQ(failover.endpoint(), server.endpoint());
  EXPECT_TRUE(failover.client().ListWorlds().ok());
}

TEST(ServerFailover, MovesToTheNextServerThatAnswers) {
  RestartableServer first;
  RestartableServer second;
  ASSERT_TRUE(first.running() && second.running());
  ServerFailover failover = Failover({first.endpoint(), second.endpoint()}, kHangGuard);
  first.KillNine();
  std::vector<std::string> lines;
  const p2p::Status s = failover.Reconnect([&lines](const std::string& l) { lines.push_back(l); });
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(failover.endpoint(), second.endpoint());
  EXPECT_TRUE(failover.client().ListWorlds().ok());
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[1].find("server " + second.endpoint() + " answers"), std::string::npos)
      << lines[1];
}

TEST(ServerFailover, AConnectionAfterTheFirstWaitsForAnAbsentServer) {
  RestartableServer server;
  ASSERT_TRUE(server.running());
  const std::vector<std::string> endpoints = {server.endpoint()};
  ReconnectPolicy policy;
  policy.wait = kHangGuard;
  server.KillNine();
  // A first contact fails at once, as a mistyped endpoint should; so does a zero wait.
  EXPECT_EQ(ServerFailover::Connect(endpoints, 0, ConnectTo(endpoints), policy).status().code(),
            p2p::StatusCode::kUnavailable);
  EXPECT_EQ(ServerFailover::ConnectOrWait(endpoints, 0, ConnectTo(endpoints),
                                          {.wait = std::chrono::milliseconds(0)}, {})
                .status()
                .code(),
            p2p::StatusCode::kUnavailable);
  // Back well after the first attempt's timeout (kTimeoutMs).
  std::thread restart([&server] {
    std::this_thread::sleep_for(std::chrono::milliseconds(2 * kTimeoutMs));
    server.Restart();
  });
  std::vector<std::string> lines;
  auto failover =
      ServerFailover::ConnectOrWait(endpoints, 0, ConnectTo(endpoints), policy,
                                    [&lines](const std::string& l) { lines.push_back(l); });
  restart.join();
  ASSERT_TRUE(failover.ok()) << failover.status().message();
  EXPECT_TRUE(failover->waits());
  EXPECT_TRUE(failover->client().ListWorlds().ok());
  ASSERT_GE(lines.size(), 2u);
  EXPECT_NE(lines.front().find("does not answer"), std::string::npos) << lines.front();
  EXPECT_NE(lines.back().find("answers after"), std::string::npos) << lines.back();
}

// A step around the trials: the learning period of a probe world, as fig6-loi finds its
// variables, on `client`'s server through `steps`; its surface variables into `found`.
p2p::Status ProbeWorld(pong::client::Client& client, StepChannel& steps,
                       std::vector<std::string>& found) {
  auto world = client.CreateWorld({}, 11);
  if (!world.ok()) return world.status();
  WorldChannel channel(steps, client.endpoint());
  ClientWorld pixels(channel, world->world_id());
  p2p::Rng rng(12);
  auto perceiver = perception::LearnPerception(pixels, rng);
  if (!perceiver.ok()) return perceiver.status();
  (void)client.CloseWorld(world->world_id());
  found = (*perceiver)->surface_variable_names();
  return p2p::Status::Ok();
}

TEST(RunWithFailover, AStepLostWithItsServerRunsAgainAndEndsAsIfUndisturbed) {
  RestartableServer server;
  ASSERT_TRUE(server.running());
  std::vector<std::string> undisturbed;
  {
    auto client = pong::testing::Connect(server.endpoint());
    LockStepChannel steps(client);
    ASSERT_TRUE(ProbeWorld(client, steps, undisturbed).ok());
    ASSERT_FALSE(undisturbed.empty());
  }
  ServerFailover failover = Failover({server.endpoint()}, kHangGuard);
  int runs = 0;
  std::vector<std::string> found;
  std::vector<std::string> lines;
  const p2p::Status s = RunWithFailover(
      failover, "the probe world",
      [&](pong::client::Client& client) {
        // The first run's server is killed mid-period and restarted at once, without its world.
        InterruptedChannel steps(client, ++runs == 1 ? 200 : -1, [&server] {
          server.KillNine();
          server.Restart();
        });
        return ProbeWorld(client, steps, found);
      },
      [&lines](const std::string& l) { lines.push_back(l); });
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(runs, 2);
  EXPECT_EQ(found, undisturbed);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_TRUE(lines.front().starts_with("server lost: the probe world on " + server.endpoint()))
      << lines.front();
  EXPECT_EQ(lines.back(), "rerun: the probe world on " + server.endpoint());
}

TEST(RunWithFailover, AStepsOwnErrorIsNotRunAgain) {
  auto server = pong::testing::StartServer();
  ServerFailover failover = Failover({server.endpoint()}, kHangGuard);
  int runs = 0;
  const p2p::Status s = RunWithFailover(failover, "a bad step",
                                        [&runs](pong::client::Client& client) {
                                          ++runs;
                                          EXPECT_TRUE(client.ListWorlds().ok());
                                          return p2p::InvalidArgument("the step's own error");
                                        },
                                        {});
  EXPECT_EQ(s.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_EQ(runs, 1);
}

TEST(RunWithFailover, AServerThatDoesNotComeBackFailsTheStepWithItsLoss) {
  RestartableServer server;
  ASSERT_TRUE(server.running());
  ServerFailover failover = Failover({server.endpoint()}, std::chrono::milliseconds(500));
  int runs = 0;
  const p2p::Status s = RunWithFailover(failover, "the probe world",
                                        [&](pong::client::Client& client) {
                                          ++runs;
                                          server.KillNine();
                                          return client.ListWorlds().status();
                                        },
                                        {});
  EXPECT_TRUE(LostServer(s)) << s.message();
  EXPECT_NE(s.message().find("no server answered within"), std::string::npos) << s.message();
  EXPECT_EQ(runs, 1);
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
  RestartableServer server;
  ASSERT_TRUE(server.running());
  std::vector<TrialResult> undisturbed;
  {
    auto client = pong::testing::Connect(server.endpoint());
    for (const TrialSpec& spec : specs) {
      auto result = RunTrial(client, spec);
      ASSERT_TRUE(result.ok()) << result.status().message();
      undisturbed.push_back(std::move(result).value());
    }
  }

  InterleaveOptions options;
  options.trials = 4;
  InterleavedTrialWorker worker(Failover({server.endpoint()}, kHangGuard), options);
  std::vector<std::optional<p2p::Result<TrialResult>>> results(specs.size());
  std::thread restart;
  size_t next = 0;
  std::vector<std::string> lines;
  worker.Run(
      [&]() -> std::optional<TrialTask> {
        if (next == specs.size()) return std::nullopt;
        const size_t i = next++;
        return TrialTask{specs[i],
                         [&, i](p2p::Result<TrialResult> result) {
                           if (!restart.joinable()) {  // the first trial to finish
                             server.KillNine();
                             restart = std::thread([&] {
                               std::this_thread::sleep_for(std::chrono::milliseconds(GetParam()));
                               server.Restart();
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
    EXPECT_TRUE(**results[i] == undisturbed[i]) << "the rerun differs from the undisturbed run";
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
  RestartableServer server;
  ASSERT_TRUE(server.running());
  InterleaveOptions options;
  options.trials = 3;
  InterleavedTrialWorker worker(Failover({server.endpoint()}, std::chrono::milliseconds(500)),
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
                           server.KillNine();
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
