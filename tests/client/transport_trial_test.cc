// A bootstrapping agent's trials give the same results over both transports of the embedded
// server (direct calls in the process, or a ZeroMQ socket on inproc://), lock-step and
// interleaved with their ticks sent as batches.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <optional>
#include <vector>

#include "agent/runtime/interleaved_trial_worker.h"
#include "agent/runtime/server_failover.h"
#include "agent/runtime/trial.h"
#include "embedded/embedded_server.h"
#include "pong/client/client.h"
#include "tests/support/trial_spec.h"

namespace {

using bootstrap::runtime::AgentKind;
using bootstrap::runtime::TrialResult;
using bootstrap::runtime::TrialSpec;
using bootstrap::testing::Spec;
using pong::server::EmbeddedServer;
using pong::server::EmbeddedTransport;

// The trials, the leave-one-in one long enough to refine (its evaluation episodes included).
std::vector<TrialSpec> Specs() {
  return {Spec(AgentKind::kLeaveOneIn, 10, 2), Spec(AgentKind::kFull, 3, 6),
          Spec(AgentKind::kTileDerived, 3, 5)};
}

pong::client::Client Connect(const EmbeddedServer& server) {
  auto client = pong::client::Client::Connect(server.endpoint(), {.context = server.context()});
  EXPECT_TRUE(client.ok()) << client.status().message();
  return std::move(client).value();
}

// Runs every trial of Specs() on one embedded server reached by `transport`: lock-step
// (RunTrial) when `interleave` is 0, otherwise `interleave` at once in batches.
std::vector<TrialResult> RunAll(EmbeddedTransport transport, int interleave) {
  auto server = EmbeddedServer::Start(pong::client::Context(), {.transport = transport});
  EXPECT_TRUE(server.ok()) << server.status().message();
  const std::vector<TrialSpec> specs = Specs();
  std::vector<std::optional<TrialResult>> results(specs.size());
  if (interleave == 0) {
    pong::client::Client client = Connect(*server);
    for (size_t i = 0; i < specs.size(); ++i) {
      auto result = bootstrap::runtime::RunTrial(client, specs[i]);
      EXPECT_TRUE(result.ok()) << result.status().message();
      if (result.ok()) results[i] = std::move(result).value();
    }
  } else {
    bootstrap::runtime::InterleavedTrialWorker worker(
        bootstrap::runtime::ServerFailover(Connect(*server)), {.trials = interleave});
    size_t next = 0;
    worker.Run(
        [&]() -> std::optional<bootstrap::runtime::TrialTask> {
          if (next == specs.size()) return std::nullopt;
          const size_t i = next++;
          return bootstrap::runtime::TrialTask{specs[i],
                                               [&results, i](p2p::Result<TrialResult> result) {
                                                 EXPECT_TRUE(result.ok())
                                                     << result.status().message();
                                                 if (result.ok())
                                                   results[i] = std::move(result).value();
                                               },
                                               fmt::format("trial {}", i)};
        },
        {}, {});
  }
  std::vector<TrialResult> out;
  out.reserve(results.size());
  for (auto& result : results) out.push_back(result ? std::move(*result) : TrialResult{});
  return out;
}

void ExpectSameTrials(const std::vector<TrialResult>& a, const std::vector<TrialResult>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_FALSE(a[i].episodes.empty()) << "trial " << i;
    EXPECT_TRUE(a[i] == b[i]) << "trial " << i << ": the episodes or the refinement differ";
  }
}

TEST(TransportTrials, LockStepTrialsAreTheSameOverBothTransports) {
  ExpectSameTrials(RunAll(EmbeddedTransport::kInProcess, 0), RunAll(EmbeddedTransport::kSocket, 0));
}

TEST(TransportTrials, InterleavedTrialsAreTheSameOverBothTransports) {
  const std::vector<TrialResult> lock_step = RunAll(EmbeddedTransport::kInProcess, 0);
  ExpectSameTrials(RunAll(EmbeddedTransport::kInProcess, 2), lock_step);
  ExpectSameTrials(RunAll(EmbeddedTransport::kSocket, 2), lock_step);
}

}  // namespace
