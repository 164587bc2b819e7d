// Perception over the real pong-server (started with --ground-truth): the agent learns through
// the client only; the test compares what it found with the server's ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "agent/perception/babbler.h"
#include "agent/perception/learning_period.h"
#include "agent/runtime/client_world.h"
#include "pong/client/client.h"
#include "pong/client/frame_decoding.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"

namespace bootstrap::perception {
namespace {

using pong::client::Client;
using pong::client::Observation;
using pong::testing::ServerProcess;

class PerceptionNetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_.emplace(pong::testing::StartServer({"--ground-truth"}));
    client_.emplace(pong::testing::Connect(*server_));
  }

  // Creates a world, learns perception on it and checks the learned background against the
  // true one, pixel for pixel.
  std::unique_ptr<LearnedPerceiver> LearnChecked(const pong::v1::WorldConfig& overrides,
                                                 uint64_t seed) {
    auto spec = client_->CreateWorld(overrides, seed);
    EXPECT_TRUE(spec.ok()) << spec.status().message();
    if (!spec.ok()) return nullptr;
    world_ = spec->world_id();
    config_ = spec->config();
    p2p::Rng rng(p2p::DeriveSeed(seed, "agent"));
    runtime::ClientWorld pixels(*client_, world_);
    auto learned = LearnPerception(pixels, rng);
    EXPECT_TRUE(learned.ok()) << learned.status().message();
    if (!learned.ok()) return nullptr;
    auto truth = client_->GetGroundTruth(world_);
    EXPECT_TRUE(truth.ok()) << truth.status().message();
    p2p::BitFrame background;
    EXPECT_TRUE(pong::client::DecodeFrame(truth->background(), background).ok());
    EXPECT_EQ((*learned)->background(), background) << "learned background != true background";
    return std::move(learned).value();
  }

  // Table I: l and r with static area, perimeter and x, dynamic y; p with static area and
  // perimeter, dynamic x and y; surface variables y_l, y_r, x_p, y_p.
  void ExpectTableI(const LearnedPerceiver& p) {
    EXPECT_EQ(p.surface_variable_names(), (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"}));
    ASSERT_EQ(p.objects().size(), 3u);
    const PerceptSet shape = PerceptSet::Of(Percept::kArea) | PerceptSet::Of(Percept::kPerimeter);
    const PerceptSet x = PerceptSet::Of(Percept::kX);
    const PerceptSet y = PerceptSet::Of(Percept::kY);
    EXPECT_EQ(p.objects()[0].name, "l");
    EXPECT_EQ(p.objects()[0].static_percepts, shape | x);
    EXPECT_EQ(p.objects()[0].dynamic_percepts, y);
    EXPECT_EQ(p.objects()[1].name, "r");
    EXPECT_EQ(p.objects()[1].static_percepts, shape | x);
    EXPECT_EQ(p.objects()[1].dynamic_percepts, y);
    EXPECT_EQ(p.objects()[2].name, "p");
    EXPECT_EQ(p.objects()[2].static_percepts, shape);
    EXPECT_EQ(p.objects()[2].dynamic_percepts, x | y);
  }

  // Plays `episodes` episodes (at least `min_frames` frames) with babbling actions and
  // compares every frame's surface values with the ground truth, whenever the puck is apart
  // from the paddle in question and wholly inside the frame. With pixel noise, the truth is
  // the centroid of the object's rendered (rounded) pixels; without, the real-valued centre.
  void CheckAgainstTruth(LearnedPerceiver& p, int episodes, int min_frames, bool noisy) {
    const pong::v1::WorldConfig& c = config_;
    const double puck_half = (c.puck_size() - 1) / 2.0;
    const double paddle_half = (c.paddle_height() - 1) / 2.0;
    const double paddle_x_half = (c.paddle_width() - 1) / 2.0;
    p2p::Rng rng(123);
    Babbler babbler(static_cast<int>(c.height()), 0.125, 0.5);
    Observation obs;
    int frames = 0;
    int checked_puck = 0;
    int episode = 0;
    while (episode < episodes || frames < min_frames) {
      auto reset = client_->Reset(world_);
      ASSERT_TRUE(reset.ok()) << reset.status().message();
      obs = std::move(reset).value();
      p.BeginEpisode();
      babbler.BeginEpisode();
      ++episode;
      while (true) {
        p.Observe(obs.frame());
        ++frames;
        auto truth = client_->GetGroundTruth(world_);
        ASSERT_TRUE(truth.ok()) << truth.status().message();
        const double px = std::floor(truth->puck_x() + 0.5);
        const double py = std::floor(truth->puck_y() + 0.5);
        const int size = static_cast<int>(c.puck_size());
        const bool inside = px >= 1 && px + size <= c.width() - 1;
        // Apart: two or more empty pixels between the puck and the paddle (one noise pixel
        // can bridge a one-pixel gap, and then they are touching).
        const bool rows_apart =
            py + size + 1 < truth->paddle_y() || py > truth->paddle_y() + c.paddle_height() + 1;
        const bool apart_l = rows_apart || px > truth->left_paddle_x() + c.paddle_width() + 1;
        const bool apart_r = rows_apart || px + size + 1 < truth->right_paddle_x();
        const std::span<const double> v = p.surface_values();
        const double paddle_y = truth->paddle_y() + paddle_half;
        const double tol = 0.5 + 1e-9;
        if (apart_l) {
          ASSERT_NEAR(v[0], paddle_y, tol) << "y_l, episode " << episode << " step " << obs.step;
          const Tracker* l = p.TrackerOf(0);
          ASSERT_NE(l, nullptr);
          ASSERT_NEAR(l->values()[0], truth->left_paddle_x() + paddle_x_half, tol) << "l swapped";
        }
        if (apart_r) {
          ASSERT_NEAR(v[1], paddle_y, tol) << "y_r, episode " << episode << " step " << obs.step;
          const Tracker* r = p.TrackerOf(1);
          ASSERT_NE(r, nullptr);
          ASSERT_NEAR(r->values()[0], truth->right_paddle_x() + paddle_x_half, tol) << "r swapped";
        }
        if (inside && apart_l && apart_r) {
          const double tx = (noisy ? px : truth->puck_x()) + puck_half;
          const double ty = (noisy ? py : truth->puck_y()) + puck_half;
          ASSERT_NEAR(v[2], tx, tol) << "x_p, episode " << episode << " step " << obs.step;
          ASSERT_NEAR(v[3], ty, tol) << "y_p, episode " << episode << " step " << obs.step;
          ++checked_puck;
        }
        if (obs.episode_over()) break;
        const Action action = babbler.Next(Babbler::TrackingActions(), rng);
        ASSERT_TRUE(client_->Step(world_, action, obs).ok());
      }
    }
    EXPECT_GT(checked_puck, frames / 2);
  }

  std::optional<ServerProcess> server_;
  std::optional<Client> client_;
  uint64_t world_ = 0;
  pong::v1::WorldConfig config_;
};

TEST_F(PerceptionNetTest, DefaultWorldMatchesGroundTruthAndTableI) {
  std::unique_ptr<LearnedPerceiver> p = LearnChecked({}, 2026);
  ASSERT_NE(p, nullptr);
  ExpectTableI(*p);
  // 100 episodes and at least 10,000 frames: centroids within 0.5 px, identities never swap.
  CheckAgainstTruth(*p, 100, 10000, false);
}

TEST_F(PerceptionNetTest, PixelNoiseMatchesGroundTruthAndTableI) {
  pong::v1::WorldConfig overrides;
  overrides.set_pixel_noise(0.001);
  std::unique_ptr<LearnedPerceiver> p = LearnChecked(overrides, 7);
  ASSERT_NE(p, nullptr);
  ExpectTableI(*p);
  CheckAgainstTruth(*p, 20, 2000, true);
}

TEST_F(PerceptionNetTest, OtherSizesAndSpeedsMatchGroundTruthAndTableI) {
  pong::v1::WorldConfig overrides;
  overrides.set_width(400);
  overrides.set_height(240);
  overrides.set_wall_thickness(3);
  overrides.set_paddle_width(5);
  overrides.set_paddle_height(40);
  overrides.set_paddle_margin(16);
  overrides.set_paddle_speed(3);
  overrides.set_puck_size(6);
  overrides.set_puck_speed_x(4.0);
  overrides.set_puck_vy_max(1.0);
  std::unique_ptr<LearnedPerceiver> p = LearnChecked(overrides, 11);
  ASSERT_NE(p, nullptr);
  ExpectTableI(*p);
  CheckAgainstTruth(*p, 20, 2000, false);
}

TEST_F(PerceptionNetTest, SlowPaddlesAndSmallPuckMatchGroundTruthAndTableI) {
  pong::v1::WorldConfig overrides;
  overrides.set_paddle_speed(1);
  overrides.set_puck_size(3);
  overrides.set_puck_speed_x(2.0);
  std::unique_ptr<LearnedPerceiver> p = LearnChecked(overrides, 13);
  ASSERT_NE(p, nullptr);
  ExpectTableI(*p);
  CheckAgainstTruth(*p, 10, 1000, false);
}

TEST_F(PerceptionNetTest, LearnPerceptionReturnsThePerceiverContract) {
  auto spec = client_->CreateWorld({}, 5);
  ASSERT_TRUE(spec.ok());
  p2p::Rng rng(5);
  runtime::ClientWorld pixels(*client_, spec->world_id());
  auto perceiver = LearnPerception(pixels, rng);
  ASSERT_TRUE(perceiver.ok()) << perceiver.status().message();
  EXPECT_EQ((*perceiver)->surface_variable_names(),
            (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"}));
  // Before the first frame of an episode nothing is tracked.
  (*perceiver)->BeginEpisode();
  for (double v : (*perceiver)->surface_values()) EXPECT_TRUE(std::isnan(v));
}

TEST_F(PerceptionNetTest, BadConfigIsAnError) {
  auto spec = client_->CreateWorld({}, 5);
  ASSERT_TRUE(spec.ok());
  p2p::Rng rng(5);
  PerceptionConfig config;
  config.delta = 0;
  runtime::ClientWorld pixels(*client_, spec->world_id());
  auto perceiver = LearnPerception(pixels, rng, config);
  ASSERT_FALSE(perceiver.ok());
  EXPECT_EQ(perceiver.status().code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_NE(perceiver.status().message().find("delta"), std::string::npos);
}

}  // namespace
}  // namespace bootstrap::perception
