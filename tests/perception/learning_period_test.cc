// The whole learning period on frames rendered in-process by pong::world (tests may use the
// world; the agent library does not), hermetic and fast. perception_net_test repeats the
// checks over the real server.
#include "agent/perception/learning_period.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "agent/perception/babbler.h"
#include "agent/perception/learned_perceiver.h"
#include "server/world/world.h"
#include "tests/perception/local_learning.h"

namespace bootstrap::perception {
namespace {

using test_support::LearnLocally;

std::string Describe(const LearnedPerceiver& p) {
  std::string s;
  for (const ObjectModel& o : p.objects()) {
    s += o.name + ": S{";
    for (Percept q : kAllPercepts) {
      if (o.static_percepts.Contains(q))
        s += std::string(PerceptName(q)) + "=" + std::to_string(o.values[static_cast<size_t>(q)]) +
             " ";
    }
    s += "} D{";
    for (Percept q : kAllPercepts) {
      if (o.dynamic_percepts.Contains(q)) s += std::string(PerceptName(q)) + " ";
    }
    s += "} presence " + std::to_string(o.presence) + "\n";
  }
  return s;
}

void ExpectTableI(const LearnedPerceiver& p, const pong::world::WorldConfig& wc) {
  SCOPED_TRACE(Describe(p));
  EXPECT_EQ(p.surface_variable_names(), (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"}));
  ASSERT_EQ(p.objects().size(), 3u);
  const PerceptSet shape = PerceptSet::Of(Percept::kArea) | PerceptSet::Of(Percept::kPerimeter);
  const PerceptSet paddle_static = shape | PerceptSet::Of(Percept::kX);
  EXPECT_EQ(p.objects()[0].name, "l");
  EXPECT_EQ(p.objects()[0].static_percepts, paddle_static);
  EXPECT_EQ(p.objects()[1].name, "r");
  EXPECT_EQ(p.objects()[1].static_percepts, paddle_static);
  EXPECT_EQ(p.objects()[2].name, "p");
  EXPECT_EQ(p.objects()[2].static_percepts, shape);
  const double paddle_area = wc.paddle_width * wc.paddle_height;
  EXPECT_NEAR(p.objects()[0].values[static_cast<size_t>(Percept::kArea)], paddle_area,
              0.05 * paddle_area);
  EXPECT_NEAR(p.objects()[0].values[static_cast<size_t>(Percept::kX)],
              wc.left_paddle_x() + (wc.paddle_width - 1) / 2.0, 0.1);
  EXPECT_NEAR(p.objects()[1].values[static_cast<size_t>(Percept::kX)],
              wc.right_paddle_x() + (wc.paddle_width - 1) / 2.0, 0.1);
  const double puck_area = wc.puck_size * wc.puck_size;
  EXPECT_NEAR(p.objects()[2].values[static_cast<size_t>(Percept::kArea)], puck_area,
              0.1 * puck_area);
}

// Plays `episodes` episodes of babbling and compares the surface values with the rendered
// truth (the centroid of each object's pixels) whenever the puck is wholly inside the frame
// and 2+ px from the paddle in question; checks the paddles' identities by their x.
void ExpectTracking(test_support::LocalLearning& l, const pong::world::WorldConfig& wc,
                    int episodes, uint64_t seed) {
  LearnedPerceiver& p = *l.perceiver;
  p2p::Rng rng(seed);
  Babbler babbler(wc.height, 0.125, 0.5);
  p2p::BitFrame frame;
  int checked = 0;
  int frames = 0;
  const double tol = 0.5;
  for (int episode = 0; episode < episodes; ++episode) {
    l.world.Reset();
    p.BeginEpisode();
    babbler.BeginEpisode();
    while (true) {
      l.world.Render(frame);
      p.Observe(frame);
      ++frames;
      const pong::world::WorldState& s = l.world.state();
      const double px = std::floor(s.puck_x + 0.5);
      const double py = std::floor(s.puck_y + 0.5);
      const int size = wc.puck_size;
      const bool inside = px >= 1 && px + size <= wc.width - 1;
      const bool rows_apart = py + size + 1 < s.paddle_y || py > s.paddle_y + wc.paddle_height + 1;
      const bool apart_l = rows_apart || px > wc.left_paddle_x() + wc.paddle_width + 1;
      const bool apart_r = rows_apart || px + size + 1 < wc.right_paddle_x();
      const std::span<const double> v = p.surface_values();
      ASSERT_EQ(v.size(), 4u);
      const double paddle_y = s.paddle_y + (wc.paddle_height - 1) / 2.0;
      const double half_width = (wc.paddle_width - 1) / 2.0;
      if (apart_l) {
        ASSERT_NEAR(v[0], paddle_y, tol) << "episode " << episode << " step " << s.step;
        ASSERT_NE(p.TrackerOf(0), nullptr);
        ASSERT_NEAR(p.TrackerOf(0)->values()[0], wc.left_paddle_x() + half_width, tol);
      }
      if (apart_r) {
        ASSERT_NEAR(v[1], paddle_y, tol) << "episode " << episode << " step " << s.step;
        ASSERT_NE(p.TrackerOf(1), nullptr);
        ASSERT_NEAR(p.TrackerOf(1)->values()[0], wc.right_paddle_x() + half_width, tol);
      }
      if (inside && apart_l && apart_r) {
        ASSERT_NEAR(v[2], px + (size - 1) / 2.0, tol)
            << "episode " << episode << " step " << s.step;
        ASSERT_NEAR(v[3], py + (size - 1) / 2.0, tol)
            << "episode " << episode << " step " << s.step;
        ++checked;
      }
      if (l.world.episode_over()) break;
      l.world.Step(babbler.Next(Babbler::TrackingActions(), rng));
    }
  }
  EXPECT_GT(checked, frames / 2);
}

struct WorldCase {
  const char* name;
  pong::world::WorldConfig config;
};

std::vector<WorldCase> Cases() {
  std::vector<WorldCase> cases;
  cases.push_back({"default", {}});
  pong::world::WorldConfig noisy;
  noisy.pixel_noise = 0.001;
  cases.push_back({"pixel_noise", noisy});
  pong::world::WorldConfig big;
  big.width = 400;
  big.height = 240;
  big.wall_thickness = 3;
  big.paddle_width = 5;
  big.paddle_height = 40;
  big.paddle_margin = 16;
  big.paddle_speed = 3;
  big.puck_size = 6;
  big.puck_speed_x = 4.0;
  big.puck_vy_max = 1.0;
  cases.push_back({"big_fast", big});
  pong::world::WorldConfig slow;
  slow.paddle_speed = 1;
  slow.puck_size = 3;
  slow.puck_speed_x = 2.0;
  slow.pixel_noise = 0.001;
  cases.push_back({"slow_small_noisy", slow});
  pong::world::WorldConfig fast;
  fast.puck_size = 2;
  fast.puck_speed_x = 6.0;
  fast.puck_vy_max = 2.0;
  fast.english = 1.0;
  fast.random_x_direction = true;
  cases.push_back({"tiny_fast_english", fast});
  pong::world::WorldConfig small;
  small.width = 160;
  small.height = 120;
  small.paddle_height = 20;
  small.paddle_margin = 4;
  cases.push_back({"small_field", small});
  return cases;
}

class LearningPeriodWorlds : public ::testing::TestWithParam<WorldCase> {};

// Over 8 seeds per world: the learned background is the true one pixel for pixel, the
// static/dynamic split is Table I, centroids follow the truth and identities hold.
TEST_P(LearningPeriodWorlds, BackgroundTableIAndTracking) {
  const pong::world::WorldConfig& wc = GetParam().config;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    test_support::LocalLearning l = LearnLocally(wc, seed);
    ASSERT_NE(l.perceiver, nullptr);
    p2p::BitFrame truth;
    l.world.RenderBackground(truth);
    EXPECT_EQ(l.perceiver->background(), truth);
    ExpectTableI(*l.perceiver, wc);
    ExpectTracking(l, wc, 10, seed);
  }
}

INSTANTIATE_TEST_SUITE_P(Worlds, LearningPeriodWorlds, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<WorldCase>& param) {
                           return std::string(param.param.name);
                         });

TEST(LearningPeriod, NothingMovingIsAnError) {
  PerceptionConfig config;
  config.background_steps = 10;
  config.tracking_steps = 10;
  LearningPeriod learner(config, 50, 40);
  p2p::BitFrame still(50, 40);
  still.SetRowSpan(0, 0, 49);
  while (learner.phase() != LearningPeriod::Phase::kDone) learner.Observe(still);
  EXPECT_EQ(learner.background()->CountOn(), 50u);
  auto perceiver = learner.Finish();
  ASSERT_FALSE(perceiver.ok());
  EXPECT_EQ(perceiver.status().code(), p2p::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace bootstrap::perception
