// The experiment library over the real trial runner (runtime::InterleavedTrialWorker) and a
// real pong-server embedded in the test process (cli::ServerPool, inproc): a small fig5 run
// gives the same results whatever --jobs and when split into shards and merged.

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "agent/cli/server_pool.h"
#include "agent/experiment/experiment_runner.h"
#include "agent/runtime/interleaved_trial_worker.h"
#include "tests/experiment/experiment_test_support.h"
#include "tests/support/temp_path.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;

TEST(EndToEnd, RealTrialsIgnoreJobsAndShards) {
  auto pool = cli::ServerPool::Open({});
  ASSERT_TRUE(pool.ok()) << pool.status().message();
  const fs::path root = pong::testing::UniqueTempPath("experiment_e2e");
  fs::remove_all(root);

  ExperimentConfig config = DefaultConfig(ExperimentKind::kFig5);
  config.trials = 3;
  config.episodes = 3;
  config.seed = 5;
  RunOptions options;
  options.progress = false;
  options.plots = false;

  options.jobs = 1;
  auto one = RunExperiment(config, root / "one", InterleavedWorkers(*pool, 1), options);
  ASSERT_TRUE(one.ok()) << one.status().message();
  EXPECT_EQ(one->units_run, 12);
  EXPECT_GT(one->steps, 0);
  // The random agent uses no variables; the full one all ten of Table II.
  const auto rows = Slurp(root / "one" / "trials.csv");
  EXPECT_NE(rows.find("\"random\",0,1,"), std::string::npos);
  EXPECT_NE(rows.find("y_r - y_p"), std::string::npos);

  options.jobs = 3;
  auto three = RunExperiment(config, root / "three", InterleavedWorkers(*pool, 1), options);
  ASSERT_TRUE(three.ok()) << three.status().message();
  EXPECT_EQ(Slurp(root / "one" / "summary.json"), Slurp(root / "three" / "summary.json"));
  EXPECT_EQ(rows, Slurp(root / "three" / "trials.csv"));

  std::vector<fs::path> shards;
  for (int i = 0; i < 2; ++i) {
    ExperimentConfig part = config;
    part.shard = {i, 2};
    shards.push_back(root / ("shard" + std::to_string(i)));
    auto r = RunExperiment(part, shards.back(), InterleavedWorkers(*pool, 1), options);
    ASSERT_TRUE(r.ok()) << r.status().message();
  }
  auto merged = MergeShards(shards, root / "merged", options);
  ASSERT_TRUE(merged.ok()) << merged.status().message();
  EXPECT_EQ(Slurp(root / "one" / "summary.json"), Slurp(root / "merged" / "summary.json"));
  EXPECT_EQ(rows, Slurp(root / "merged" / "trials.csv"));
  fs::remove_all(root);
}

}  // namespace
}  // namespace bootstrap::experiment
