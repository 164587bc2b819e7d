// The whole learning period on frames rendered in-process by pong::world (tests may use the
// world; the agent library does not), hermetic and fast. perception_net_test repeats the
// checks over the real server.
#include "agent/perception/perception_learner.h"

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

using testing::LearnLocally;
using testing::ToWorld;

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

TEST(PerceptionLearner, DefaultWorldBackgroundAndTableI) {
  const pong::world::WorldConfig wc;
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    testing::LocalLearning l = LearnLocally(wc, seed);
    ASSERT_NE(l.perceiver, nullptr);
    p2p::BitFrame truth;
    l.world.RenderBackground(truth);
    EXPECT_EQ(l.perceiver->background(), truth);
    ExpectTableI(*l.perceiver, wc);
  }
}

TEST(PerceptionLearner, PixelNoiseBackgroundAndTableI) {
  pong::world::WorldConfig wc;
  wc.pixel_noise = 0.001;
  for (uint64_t seed : {4, 5}) {
    SCOPED_TRACE(seed);
    testing::LocalLearning l = LearnLocally(wc, seed);
    ASSERT_NE(l.perceiver, nullptr);
    p2p::BitFrame truth;
    l.world.RenderBackground(truth);
    EXPECT_EQ(l.perceiver->background(), truth);
    ExpectTableI(*l.perceiver, wc);
  }
}

TEST(PerceptionLearner, OtherSizesAndSpeedsBackgroundAndTableI) {
  pong::world::WorldConfig wc;
  wc.width = 400;
  wc.height = 240;
  wc.wall_thickness = 3;
  wc.paddle_width = 5;
  wc.paddle_height = 40;
  wc.paddle_margin = 16;
  wc.paddle_speed = 3;
  wc.puck_size = 6;
  wc.puck_speed_x = 4.0;
  wc.puck_vy_max = 1.0;
  for (uint64_t seed : {6, 7}) {
    SCOPED_TRACE(seed);
    testing::LocalLearning l = LearnLocally(wc, seed);
    ASSERT_NE(l.perceiver, nullptr);
    p2p::BitFrame truth;
    l.world.RenderBackground(truth);
    EXPECT_EQ(l.perceiver->background(), truth);
    ExpectTableI(*l.perceiver, wc);
  }
}

TEST(PerceptionLearner, SlowPaddlesSmallPuckBackgroundAndTableI) {
  pong::world::WorldConfig wc;
  wc.paddle_speed = 1;
  wc.puck_size = 3;
  wc.puck_speed_x = 2.0;
  testing::LocalLearning l = LearnLocally(wc, 8);
  ASSERT_NE(l.perceiver, nullptr);
  p2p::BitFrame truth;
  l.world.RenderBackground(truth);
  EXPECT_EQ(l.perceiver->background(), truth);
  ExpectTableI(*l.perceiver, wc);
}

TEST(LearnedPerceiver, CentroidsFollowTheObjectsAndIdentitiesHold) {
  const pong::world::WorldConfig wc;
  testing::LocalLearning l = LearnLocally(wc, 11);
  ASSERT_NE(l.perceiver, nullptr);
  LearnedPerceiver& p = *l.perceiver;
  p2p::Rng rng(99);
  Babbler babbler(wc.height, 0.125, 0.5);
  p2p::BitFrame frame;
  int checked = 0;
  for (int episode = 0; episode < 20; ++episode) {
    l.world.Reset();
    p.BeginEpisode();
    babbler.BeginEpisode();
    while (true) {
      l.world.Render(frame);
      p.Observe(frame);
      const auto& s = l.world.state();
      const double half_paddle = (wc.paddle_height - 1) / 2.0;
      const double puck_x = std::floor(s.puck_x + 0.5) + (wc.puck_size - 1) / 2.0;
      const double puck_y = std::floor(s.puck_y + 0.5) + (wc.puck_size - 1) / 2.0;
      // Apart: the puck is wholly inside the frame and 2+ px from either paddle.
      const bool apart = s.puck_x >= 1 && s.puck_x + wc.puck_size <= wc.width - 1 &&
                         (s.puck_x > wc.left_paddle_x() + wc.paddle_width + 1 &&
                          s.puck_x + wc.puck_size < wc.right_paddle_x() - 1);
      const std::span<const double> v = p.surface_values();
      ASSERT_EQ(v.size(), 4u);
      EXPECT_DOUBLE_EQ(v[0], s.paddle_y + half_paddle);
      EXPECT_DOUBLE_EQ(v[1], s.paddle_y + half_paddle);
      if (apart) {
        EXPECT_DOUBLE_EQ(v[2], puck_x);
        EXPECT_DOUBLE_EQ(v[3], puck_y);
        ++checked;
      }
      if (l.world.episode_over()) break;
      l.world.Step(ToWorld(babbler.Next(Babbler::TrackingActions(), rng)));
    }
  }
  EXPECT_GT(checked, 500);
}

}  // namespace
}  // namespace bootstrap::perception
