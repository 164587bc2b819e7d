// The learning period's background on every world variant of `experiment robustness` (those
// whose paddles span a large share of the field, 150 x 100 and 300 x 200 with 60-row paddles,
// and all the others), over the experiment's 50 trial seeds, checked against ground truth
// (tests may read it; the agent does not). Prints what it measured: how many trials the plain
// per-pixel mode got wrong, and the margins of the off-run rule (background_model.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "agent/perception/background_model.h"
#include "agent/perception/learned_perceiver.h"
#include "pong/common/rng.h"
#include "server/world/world.h"
#include "tests/perception/local_learning.h"

namespace bootstrap::perception {
namespace {

struct RobustnessCase {
  const char* name;
  pong::world::WorldConfig config;
  int plain_mode_wrong;  // trials whose plain per-pixel mode differs from the truth (measured)
  // Trials with Table I: all, but at noise 0.01 three see the puck's perimeter dynamic (the
  // noise's doing, as in docs/RESULTS.md's robustness table, not the background's).
  int table_i = 50;
};

std::vector<RobustnessCase> RobustnessCases() {
  std::vector<RobustnessCase> cases;
  // The variants whose plain mode was right: the off-run rule must leave their background,
  // hence their whole run, as it was.
  cases.push_back({"clean", {}, 0});
  struct Noise {
    const char* name;
    double p;
    int table_i;
  };
  for (const Noise& n : {Noise{"noise_0001", 0.001, 50}, Noise{"noise_0003", 0.003, 50},
                         Noise{"noise_001", 0.01, 47}}) {
    pong::world::WorldConfig noisy;
    noisy.pixel_noise = n.p;
    cases.push_back({n.name, noisy, 0, n.table_i});
  }
  pong::world::WorldConfig english;
  english.english = 0.5;
  cases.push_back({"english_05", english, 0});
  pong::world::WorldConfig random_x;
  random_x.random_x_direction = true;
  cases.push_back({"random_x", random_x, 0});
  pong::world::WorldConfig large_450;
  large_450.width = 450;
  large_450.height = 300;
  cases.push_back({"large_450x300", large_450, 0});
  pong::world::WorldConfig small;
  small.width = 150;
  small.height = 100;
  cases.push_back({"small_150x100", small, 30});
  pong::world::WorldConfig tall;
  tall.paddle_height = 60;
  cases.push_back({"paddles_60", tall, 27});
  pong::world::WorldConfig short_paddles;
  short_paddles.paddle_height = 15;
  cases.push_back({"paddles_15", short_paddles, 0});
  pong::world::WorldConfig large;
  large.width = 600;
  large.height = 400;
  cases.push_back({"large_600x400", large, 0});
  return cases;
}

class RobustnessBackground : public ::testing::TestWithParam<RobustnessCase> {};

// The seeds of trial k of `experiment robustness` (docs/experiments.md, "Trials and seeds"):
// the world's, and the learning period's babbling.
uint64_t WorldSeed(uint64_t k) { return p2p::DeriveSeed(1, "world", k); }
uint64_t BabbleSeed(uint64_t k) {
  return p2p::DeriveSeed(p2p::DeriveSeed(1, "agent", k), "perception");
}

// Over the 50 trials: the plain mode fails as measured on the worlds where it does; the
// background with the off-run rule is the truth pixel for pixel in every trial, and Table I
// (3 objects, surface variables y_l y_r x_p y_p) follows in the trials the case expects.
TEST_P(RobustnessBackground, TruthInEveryTrial) {
  const RobustnessCase& c = GetParam();
  const PerceptionConfig config;
  int plain_wrong = 0;
  int table_i = 0;
  uint32_t longest_static_off = 0;           // over the true background's on-pixels
  uint32_t shortest_mover_off = UINT32_MAX;  // over off-pixels the plain mode had on
  for (uint64_t k = 0; k < 50; ++k) {
    SCOPED_TRACE(::testing::Message() << "trial " << k);
    test_support::LocalPeriod lp =
        test_support::RunLearningPeriodLocally(c.config, WorldSeed(k), BabbleSeed(k), config);
    p2p::BitFrame truth;
    lp.world.RenderBackground(truth);
    const BackgroundModel& model = lp.period->background_model();
    bool plain_ok = true;
    for (int y = 0; y < c.config.height; ++y) {
      for (int x = 0; x < c.config.width; ++x) {
        const bool plain = 2 * model.on_count(x, y) > static_cast<uint32_t>(model.frames());
        if (truth.Get(x, y)) {
          longest_static_off = std::max(longest_static_off, model.longest_off_run(x, y));
        } else if (plain) {
          shortest_mover_off = std::min(shortest_mover_off, model.longest_off_run(x, y));
        }
        plain_ok = plain_ok && plain == truth.Get(x, y);
      }
    }
    plain_wrong += !plain_ok;
    ASSERT_TRUE(lp.period->background().has_value());
    EXPECT_EQ(*lp.period->background(), truth);
    auto perceiver = lp.period->Finish();
    ASSERT_TRUE(perceiver.ok()) << perceiver.status().message();
    const bool ok = (*perceiver)->objects().size() == 3 &&
                    (*perceiver)->surface_variable_names() ==
                        std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"};
    table_i += ok;
  }
  std::printf(
      "%s: plain mode wrong in %d of 50 trials; longest off-run of a static on-pixel %u, "
      "shortest longest-off-run of a mover pixel the plain mode kept %u; Table I in %d of 50\n",
      c.name, plain_wrong, longest_static_off, shortest_mover_off, table_i);
  EXPECT_EQ(plain_wrong, c.plain_mode_wrong);
  EXPECT_LE(longest_static_off, static_cast<uint32_t>(config.background_max_off_run));
  if (plain_wrong > 0) {
    EXPECT_GT(shortest_mover_off, static_cast<uint32_t>(config.background_max_off_run));
  }
  EXPECT_EQ(table_i, c.table_i);
}

INSTANTIATE_TEST_SUITE_P(Worlds, RobustnessBackground, ::testing::ValuesIn(RobustnessCases()),
                         [](const ::testing::TestParamInfo<RobustnessCase>& param) {
                           return std::string(param.param.name);
                         });

}  // namespace
}  // namespace bootstrap::perception
