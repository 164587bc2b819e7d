// Tracking through contact over the real pong-server (started with --ground-truth): one learned
// perception drives two perceivers on the same frames, one that splits merged components with
// the objects' shapes (track_through_contact, the default) and one that holds the touching
// objects at their last clean positions. The test (not the agent) steers the paddles toward the
// true puck with some random actions, so that hits, and thus contacts, are frequent; episodes
// are capped at 400 steps. Centroid errors against the ground truth are measured on the frames
// where the puck touches a paddle (contact) and on all frames, with how often y_l and y_r
// disagree (the world moves both paddles together): at all, and by more than half a pixel
// (pixel noise moves a centroid by less). The table is printed; the test asserts what
// tracking through contact promises.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "agent/perception/babbler.h"
#include "agent/perception/learning_period.h"
#include "agent/runtime/client_world.h"
#include "pong/client/client.h"
#include "tests/support/server_process.h"

namespace bootstrap::perception {
namespace {

using pong::client::Client;
using pong::client::Observation;
using pong::testing::ServerProcess;

// Mean and max of absolute errors, with the frames where the perceiver had no value.
struct ErrorStats {
  double sum = 0;
  double max = 0;
  int count = 0;
  int missing = 0;

  void Add(double error) {
    if (std::isnan(error)) {
      ++missing;
      return;
    }
    sum += error;
    max = std::max(max, error);
    ++count;
  }
  double mean() const { return count > 0 ? sum / count : 0; }
};

// One perceiver's errors over one class of frames.
struct FrameClassStats {
  int frames = 0;
  ErrorStats puck;              // distance of (x_p, y_p) to the drawn puck's centre
  ErrorStats paddle;            // |y_l - truth| and |y_r - truth|, both paddles pooled
  int paddles_differ = 0;       // y_l != y_r
  int paddles_differ_half = 0;  // |y_l - y_r| > 0.5 (or one of them missing)
};

struct PerceiverStats {
  FrameClassStats contact;
  FrameClassStats all;
};

struct WorldCase {
  const char* name;
  pong::v1::WorldConfig overrides;
  uint64_t seed;
};

std::vector<WorldCase> Cases() {
  std::vector<WorldCase> cases;
  cases.push_back({"default", {}, 2026});
  pong::v1::WorldConfig noisy;
  noisy.set_pixel_noise(0.001);
  cases.push_back({"pixel_noise", noisy, 7});
  pong::v1::WorldConfig big;
  big.set_width(400);
  big.set_height(240);
  big.set_wall_thickness(3);
  big.set_paddle_width(5);
  big.set_paddle_height(40);
  big.set_paddle_margin(16);
  big.set_paddle_speed(3);
  big.set_puck_size(6);
  big.set_puck_speed_x(4.0);
  big.set_puck_vy_max(1.0);
  cases.push_back({"big_fast", big, 11});
  pong::v1::WorldConfig slow;
  slow.set_paddle_speed(1);
  slow.set_puck_size(3);
  slow.set_puck_speed_x(2.0);
  cases.push_back({"slow_small", slow, 13});
  pong::v1::WorldConfig fast;
  fast.set_puck_size(2);
  fast.set_puck_speed_x(6.0);
  fast.set_puck_vy_max(2.0);
  fast.set_english(1.0);
  fast.set_random_x_direction(true);
  cases.push_back({"tiny_fast_english", fast, 17});
  return cases;
}

class ContactTrackingNetTest : public ::testing::TestWithParam<WorldCase> {
 protected:
  void SetUp() override {
    auto server = ServerProcess::Start({"--ground-truth"});
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_.emplace(std::move(server).value());
    auto client = Client::Connect(server_->endpoint());
    ASSERT_TRUE(client.ok()) << client.status().message();
    client_.emplace(std::move(client).value());
  }

  // Plays `episodes` babbling episodes and records both perceivers' errors.
  void Measure(LearnedPerceiver& tracking, LearnedPerceiver& holding, uint64_t world,
               const pong::v1::WorldConfig& c, int episodes) {
    const double puck_half = (c.puck_size() - 1) / 2.0;
    const double paddle_half = (c.paddle_height() - 1) / 2.0;
    const int size = static_cast<int>(c.puck_size());
    p2p::Rng rng(123);
    Babbler babbler(static_cast<int>(c.height()), 0.125, 0.5);
    Observation obs;
    for (int episode = 0; episode < episodes; ++episode) {
      auto reset = client_->Reset(world);
      ASSERT_TRUE(reset.ok()) << reset.status().message();
      obs = std::move(reset).value();
      tracking.BeginEpisode();
      holding.BeginEpisode();
      babbler.BeginEpisode();
      const double offset = rng.Uniform(-paddle_half, paddle_half);
      while (true) {
        tracking.Observe(obs.frame());
        holding.Observe(obs.frame());
        auto truth = client_->GetGroundTruth(world);
        ASSERT_TRUE(truth.ok()) << truth.status().message();
        const double px = std::floor(truth->puck_x() + 0.5);
        const double py = std::floor(truth->puck_y() + 0.5);
        const bool inside = px >= 1 && px + size <= c.width() - 1;
        // Contact: at most one empty pixel between the puck and a paddle (one noise pixel
        // bridges such a gap), as perception_net_test's "apart" negated.
        const bool rows_apart =
            py + size + 1 < truth->paddle_y() || py > truth->paddle_y() + c.paddle_height() + 1;
        const bool apart_l = rows_apart || px > truth->left_paddle_x() + c.paddle_width() + 1;
        const bool apart_r = rows_apart || px + size + 1 < truth->right_paddle_x();
        const bool contact = inside && (!apart_l || !apart_r);
        // A puck drawn wholly over a paddle (it passed the face, missed) has no pixel of its
        // own: its position is not in the frame, so it is not scored.
        const bool rows_within =
            py >= truth->paddle_y() && py + size <= truth->paddle_y() + c.paddle_height();
        const bool hidden =
            rows_within && ((px >= truth->left_paddle_x() &&
                             px + size <= truth->left_paddle_x() + c.paddle_width()) ||
                            (px >= truth->right_paddle_x() &&
                             px + size <= truth->right_paddle_x() + c.paddle_width()));
        const double paddle_y = truth->paddle_y() + paddle_half;
        for (int which = 0; which < 2; ++which) {
          const std::span<const double> v = (which == 0 ? tracking : holding).surface_values();
          PerceiverStats& s = stats_[which];
          for (FrameClassStats* f : {&s.all, contact ? &s.contact : nullptr}) {
            if (f == nullptr) continue;
            ++f->frames;
            f->paddle.Add(std::abs(v[0] - paddle_y));
            f->paddle.Add(std::abs(v[1] - paddle_y));
            if (!(v[0] == v[1])) ++f->paddles_differ;
            if (!(std::abs(v[0] - v[1]) <= 0.5)) ++f->paddles_differ_half;
            if (inside && !hidden)
              f->puck.Add(std::hypot(v[2] - (px + puck_half), v[3] - (py + puck_half)));
          }
        }
        if (obs.episode_over()) break;
        // Towards the puck's centre, off by a per-episode offset within the paddle's half
        // height (contacts all along the paddle), one action in five random.
        Action action = babbler.Next(Babbler::TrackingActions(), rng);
        if (!rng.Bernoulli(0.2)) {
          const double target = py + puck_half + offset;
          action = target < paddle_y - 1   ? Action::kUp
                   : target > paddle_y + 1 ? Action::kDown
                                           : Action::kSteady;
        }
        ASSERT_TRUE(client_->Step(world, action, obs).ok());
      }
    }
  }

  std::optional<ServerProcess> server_;
  std::optional<Client> client_;
  PerceiverStats stats_[2];  // [0] tracking through contact, [1] holding
};

void Print(const char* world, const char* perceiver, const char* frames, const FrameClassStats& f) {
  std::printf("| %s | %s | %s | %d | %.3f | %.3f | %d | %.3f | %.3f | %d | %.4f | %.4f |\n", world,
              perceiver, frames, f.frames, f.puck.mean(), f.puck.max, f.puck.missing,
              f.paddle.mean(), f.paddle.max, f.paddle.missing,
              f.frames > 0 ? static_cast<double>(f.paddles_differ) / f.frames : 0.0,
              f.frames > 0 ? static_cast<double>(f.paddles_differ_half) / f.frames : 0.0);
}

TEST_P(ContactTrackingNetTest, TracksThroughContact) {
  const WorldCase& w = GetParam();
  pong::v1::WorldConfig overrides = w.overrides;
  overrides.set_max_steps(400);
  auto spec = client_->CreateWorld(overrides, w.seed);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  p2p::Rng rng(p2p::DeriveSeed(w.seed, "agent"));
  runtime::ClientWorld pixels(*client_, spec->world_id());
  auto learned = LearnPerception(pixels, rng);
  ASSERT_TRUE(learned.ok()) << learned.status().message();
  ASSERT_EQ((*learned)->surface_variable_names(),
            (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"}));
  PerceptionConfig holding_config;
  holding_config.track_through_contact = false;
  LearnedPerceiver holding(holding_config, (*learned)->background(), (*learned)->objects());

  Measure(**learned, holding, spec->world_id(), spec->config(), 100);

  std::printf(
      "| world | perceiver | frames | n | puck mean | puck max | puck missing | "
      "paddle mean | paddle max | paddle missing | y_l != y_r | y_l - y_r > 0.5 |\n");
  for (int which = 0; which < 2; ++which) {
    const char* name = which == 0 ? "through contact" : "holding";
    Print(w.name, name, "contact", stats_[which].contact);
    Print(w.name, name, "all", stats_[which].all);
  }
  const PerceiverStats& t = stats_[0];
  const PerceiverStats& h = stats_[1];
  ASSERT_GE(t.contact.frames, 20) << "too few contact frames to judge";
  // Through contact the paddles stay on their pixels and agree with each other; the puck stays
  // within a pixel of its drawn centre. Holding does measurably worse on contact frames.
  EXPECT_LE(t.contact.paddle.max, 0.5 + 1e-9);
  EXPECT_LE(t.contact.puck.max, 1.5);
  EXPECT_LT(t.contact.puck.mean(), h.contact.puck.mean());
  EXPECT_LT(t.contact.paddle.mean(), h.contact.paddle.mean());
  EXPECT_LT(t.contact.paddles_differ_half, h.contact.paddles_differ_half);
  EXPECT_LE(t.all.paddles_differ_half, t.all.frames / 1000);
}

INSTANTIATE_TEST_SUITE_P(Worlds, ContactTrackingNetTest, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<WorldCase>& param) {
                           return std::string(param.param.name);
                         });

}  // namespace
}  // namespace bootstrap::perception
