// Interleaving trials changes nothing but speed: a small fig5 and a small fig6-tiles give
// byte-identical trials.csv and summary.json with K = 1 (lock-step, one trial at a time) and
// K = 5 trials per connection, with 1 and 2 jobs, over the embedded server (inproc) and over a
// real pong-server process (tcp), with packed and row-run frames.

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "agent/cli/server_pool.h"
#include "agent/experiment/experiment_runner.h"
#include "agent/runtime/interleaved_trial_worker.h"
#include "tests/experiment/experiment_test_support.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_path.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;

class Interleaving : public ::testing::TestWithParam<ExperimentKind> {
 protected:
  void SetUp() override {
    root_ = pong::testing::UniqueTempPath("interleaved");
    fs::remove_all(root_);
    config_ = DefaultConfig(GetParam());
    // fig5: 8 units; trial 0 of loi and loo refines at episode 4 (9 hits), so refinement's
    // evaluation episodes run interleaved with the other trials' steps.
    config_.trials = 2;
    config_.episodes = 5;
    config_.seed = 3;
  }
  void TearDown() override { fs::remove_all(root_); }

  // Runs the config with `batch` trials per connection and `jobs` jobs, frames in `frames`,
  // into root/name.
  fs::path Run(const cli::ServerPool& pool, int batch, int jobs, const std::string& name,
               pong::v1::FrameEncoding frames = pong::v1::FRAME_ENCODING_PACKED_BITS) {
    config_.frames = frames;
    RunOptions options;
    options.jobs = jobs;
    options.progress = false;
    options.plots = false;
    fs::path dir = root_ / name;
    auto report = RunExperiment(config_, dir, InterleavedWorkers(pool, batch), options);
    EXPECT_TRUE(report.ok()) << name << ": " << report.status().message();
    return dir;
  }

  void ExpectSame(const fs::path& reference, const fs::path& other) {
    EXPECT_EQ(Slurp(reference / "trials.csv"), Slurp(other / "trials.csv")) << other;
    EXPECT_EQ(Slurp(reference / "summary.json"), Slurp(other / "summary.json")) << other;
  }

  fs::path root_;
  ExperimentConfig config_;
};

TEST_P(Interleaving, ResultsDoNotDependOnTrialsPerConnectionJobsTransportOrFrames) {
  auto embedded = cli::ServerPool::Open({});
  ASSERT_TRUE(embedded.ok()) << embedded.status().message();
  // What --frames auto picks for the embedded server.
  ASSERT_EQ(embedded->Encoding(cli::FramesChoice::kAuto), pong::v1::FRAME_ENCODING_PACKED_BITS);
  const fs::path reference = Run(*embedded, 1, 1, "embedded-k1-j1");
  const std::string rows = Slurp(reference / "trials.csv");
  ASSERT_FALSE(rows.empty());
  if (GetParam() == ExperimentKind::kFig5) {
    // Leave-one-in refined trial 0 at episode 4: episode 5 runs with fewer than the ten
    // variables, so the runs below interleave refinement's evaluation episodes too.
    const size_t at = rows.find("\"loi\",0,5,");
    ASSERT_NE(at, std::string::npos);
    EXPECT_EQ(rows.substr(at, rows.find('\n', at) - at).find("d(y_l);d(y_r)"), std::string::npos);
  }
  ExpectSame(reference, Run(*embedded, 5, 1, "embedded-k5-j1"));
  ExpectSame(reference, Run(*embedded, 5, 2, "embedded-k5-j2"));
  ExpectSame(reference,
             Run(*embedded, 5, 2, "embedded-k5-j2-runs", pong::v1::FRAME_ENCODING_ROW_RUNS));

  auto server = pong::testing::ServerProcess::Start();
  ASSERT_TRUE(server.ok()) << server.status().message();
  auto tcp = cli::ServerPool::Open({server->endpoint()});
  ASSERT_TRUE(tcp.ok()) << tcp.status().message();
  ExpectSame(reference, Run(*tcp, 1, 2, "tcp-k1-j2"));
  ExpectSame(reference, Run(*tcp, 5, 2, "tcp-k5-j2"));
  // What --frames auto picks for a --server endpoint.
  ASSERT_EQ(tcp->Encoding(cli::FramesChoice::kAuto), pong::v1::FRAME_ENCODING_ROW_RUNS);
  ExpectSame(reference, Run(*tcp, 5, 2, "tcp-k5-j2-runs", pong::v1::FRAME_ENCODING_ROW_RUNS));
}

std::string FigureName(const ::testing::TestParamInfo<ExperimentKind>& figure) {
  return figure.param == ExperimentKind::kFig5 ? "Fig5" : "Fig6Tiles";
}

INSTANTIATE_TEST_SUITE_P(SmallFigures, Interleaving,
                         ::testing::Values(ExperimentKind::kFig5, ExperimentKind::kFig6Tiles),
                         FigureName);

}  // namespace
}  // namespace bootstrap::experiment
