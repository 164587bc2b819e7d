// Networked tests of runtime::InterleavedTrialWorker against the real pong-server binary:
// trials interleaved on one connection, their ticks sent as batches or item by item, give
// exactly the results of lock-step RunTrial calls
// (learning period, episodes and refinement's evaluation episodes included), a failing trial
// ends alone, and a trial fits in an eighth of the documented fiber stack.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "agent/runtime/interleaved_trial_worker.h"
#include "agent/runtime/trial.h"
#include "pong/client/client.h"
#include "tests/support/test_client.h"
#include "tests/support/trial_spec.h"

namespace bootstrap::runtime {
namespace {

class Interleaved : public pong::testing::SharedServerTest {
 protected:
  // Runs `specs` on one worker with `options`; results[i] is specs[i]'s.
  static std::vector<p2p::Result<TrialResult>> RunAll(const std::vector<TrialSpec>& specs,
                                                      InterleaveOptions options) {
    std::vector<std::optional<p2p::Result<TrialResult>>> results(specs.size());
    size_t next = 0;
    int episodes = 0;
    InterleavedTrialWorker worker(ServerFailover(Connect()), options);
    worker.Run(
        [&]() -> std::optional<TrialTask> {
          if (next == specs.size()) return std::nullopt;
          const size_t i = next++;
          return TrialTask{specs[i],
                           [&results, i](p2p::Result<TrialResult> result) {
                             results[i].emplace(std::move(result));
                           },
                           fmt::format("trial {}", i)};
        },
        [&](const EpisodeRecord&, const learning::RefinementReport*) { ++episodes; }, {});
    std::vector<p2p::Result<TrialResult>> out;
    int expected_episodes = 0;
    for (size_t i = 0; i < specs.size(); ++i) {
      EXPECT_TRUE(results[i].has_value()) << "trial " << i << " never finished";
      out.push_back(results[i] ? std::move(*results[i]) : p2p::Unavailable("never finished"));
      if (out.back().ok()) expected_episodes += static_cast<int>(out.back()->episodes.size());
    }
    EXPECT_EQ(episodes, expected_episodes);
    return out;
  }
};

using bootstrap::testing::Spec;

TEST_F(Interleaved, TrialsGiveTheResultsOfLockStepTrials) {
  // Five trials on three places: the places refill as trials end, and the leave-one-in trial
  // (seed 2) refines, so its evaluation episodes share ticks with the others' steps.
  const std::vector<TrialSpec> specs = {
      Spec(AgentKind::kLeaveOneIn, 10, 2), Spec(AgentKind::kRandom, 3, 4),
      Spec(AgentKind::kTileDerived, 3, 5), Spec(AgentKind::kFull, 4, 6),
      Spec(AgentKind::kQualDerived, 2, 7)};
  auto client = Connect();
  ASSERT_TRUE(ServerTakesBatches(client));
  std::vector<TrialResult> lock_step;
  for (const TrialSpec& spec : specs) {
    auto result = RunTrial(client, spec);
    ASSERT_TRUE(result.ok()) << result.status().message();
    lock_step.push_back(std::move(result).value());
  }
  ASSERT_TRUE(lock_step[0].refinement.has_value());
  for (const bool batches : {true, false}) {
    InterleaveOptions options;
    options.trials = 3;
    options.batches = batches;
    const auto interleaved = RunAll(specs, options);
    for (size_t i = 0; i < specs.size(); ++i) {
      SCOPED_TRACE(fmt::format("trial {}, batches {}", i, batches));
      ASSERT_TRUE(interleaved[i].ok()) << interleaved[i].status().message();
      EXPECT_TRUE(*interleaved[i] == lock_step[i]) << "the trial differs from its lock-step run";
    }
  }
}

TEST_F(Interleaved, AFailingTrialEndsAloneAndEveryWorldIsClosed) {
  TrialSpec bad = Spec(AgentKind::kSingleVariable, 2, 3);
  bad.variable = learning::Variable::Diff("y_q", "y_p");
  const std::vector<TrialSpec> specs = {Spec(AgentKind::kQualDerived, 2, 1), bad,
                                        Spec(AgentKind::kRandom, 2, 2)};
  InterleaveOptions options;
  options.trials = 3;
  const auto results = RunAll(specs, options);
  ASSERT_EQ(results.size(), 3u);
  EXPECT_TRUE(results[0].ok()) << results[0].status().message();
  ASSERT_FALSE(results[1].ok());
  EXPECT_EQ(results[1].status().code(), p2p::StatusCode::kNotFound);
  EXPECT_TRUE(results[2].ok()) << results[2].status().message();
  auto client = Connect();
  auto worlds = client.ListWorlds();
  ASSERT_TRUE(worlds.ok());
  EXPECT_EQ(worlds->worlds_size(), 0);
}

TEST_F(Interleaved, ATrialFitsInAnEighthOfTheDefaultStack) {
  // The guard page turns an overflow into a fault, which would kill this test.
  InterleaveOptions options;
  options.trials = 2;
  options.stack_bytes = InterleaveOptions{}.stack_bytes / 8;
  const auto results =
      RunAll({Spec(AgentKind::kLeaveOneOut, 2, 2), Spec(AgentKind::kTileSurface, 2, 3)}, options);
  for (const auto& r : results) EXPECT_TRUE(r.ok()) << r.status().message();
}

}  // namespace
}  // namespace bootstrap::runtime
