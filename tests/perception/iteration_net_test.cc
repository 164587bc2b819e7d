// Representation iteration's perception over the real pong-server started with --ground-truth
// (docs/agent.md, "Representation iteration"). Per change kind of docs/world.md: perception is
// learned on the world without the change; on the world with the change
// (1) the change detector notices within kNoticeFrames frames of the change's first frame;
// (2) a learning period again (counting alike objects, as the iterating agent does) learns
//     the new world: the second puck is an object of its own, the obstacle is background, the
//     paddles have their new shape;
// (3) with the new model, every moving object (ground truth) has a tracker bound to a learned
//     object on it (centroid within 0.5 px of the true centre of its pixels) within
//     kWithinSteps steps of its first frame apart from the others, and on at least 95% of the
//     frames it stands apart; and the new model raises no notice.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "agent/perception/babbler.h"
#include "agent/perception/learning_period.h"
#include "agent/perception/watched_perceiver.h"
#include "agent/runtime/client_world.h"
#include "pong/client/client.h"
#include "tests/perception/true_boxes.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"

namespace bootstrap::perception {
namespace {

using pong::client::Client;
using pong::testing::ServerProcess;
using test_support::Box;
using test_support::BoxOf;
using test_support::StandsApart;

constexpr int kNoticeFrames = 40;
constexpr int kWithinSteps = 2;

// A tracker bound to a learned object sits on `b`.
bool TrackedAsObject(const LearnedPerceiver& p, const Box& b) {
  for (size_t k = 0; k < p.objects().size(); ++k) {
    const Tracker* t = p.TrackerOf(k);
    if (t == nullptr || t->missed_steps() != 0) continue;
    if (std::abs(t->values()[0] - b.cx()) <= 0.5 && std::abs(t->values()[1] - b.cy()) <= 0.5) {
      return true;
    }
  }
  return false;
}

class IterationNetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_.emplace(pong::testing::StartServer({"--ground-truth"}));
    client_.emplace(pong::testing::Connect(*server_));
  }

  // Steps 1-3 of the file comment; returns the relearned perceiver for the caller's checks.
  std::unique_ptr<LearnedPerceiver> Check(const pong::v1::ScheduledChange& change) {
    const uint64_t seed = 7;
    auto plain = client_->CreateWorld({}, seed);
    EXPECT_TRUE(plain.ok()) << plain.status().message();
    p2p::Rng babble(p2p::DeriveSeed(seed, "agent"));
    runtime::ClientWorld plain_pixels(*client_, plain->world_id());
    auto learned = LearnPerception(plain_pixels, babble);
    EXPECT_TRUE(learned.ok()) << learned.status().message();
    if (!learned.ok()) return nullptr;

    pong::v1::WorldConfig overrides;
    *overrides.add_changes() = change;
    auto changed = client_->CreateWorld(overrides, seed);
    EXPECT_TRUE(changed.ok()) << changed.status().message();
    const uint64_t world = changed->world_id();
    runtime::ClientWorld pixels(*client_, world);
    Babbler babbler(200, 0.125, 0.5);

    // (1) The old model, watched: noticed within kNoticeFrames frames of the first.
    {
      WatchedPerceiver watched(**learned, {});
      EXPECT_TRUE(pixels.Reset().ok());
      watched.BeginEpisode();
      babbler.BeginEpisode();
      for (int frame = 0; frame < kNoticeFrames && !watched.notice(); ++frame) {
        watched.Observe(pixels.frame());
        if (pixels.episode_over()) break;
        EXPECT_TRUE(pixels.Step(babbler.Next(Babbler::TrackingActions(), babble)).ok());
      }
      EXPECT_TRUE(watched.notice().has_value()) << "no notice within " << kNoticeFrames;
      if (watched.notice()) std::printf("noticed: %s\n", watched.notice()->what.c_str());
    }

    // (2) Relearned on the changed world, as the iterating agent does.
    PerceptionConfig config;
    config.count_instances = true;
    p2p::Rng rebabble(p2p::DeriveSeed(seed, "agent", 1));
    auto relearned = LearnPerception(pixels, rebabble, config);
    EXPECT_TRUE(relearned.ok()) << relearned.status().message();
    if (!relearned.ok()) return nullptr;
    LearnedPerceiver& p = **relearned;

    // (3) The new model tracks every mover as one of its objects, and explains the frames.
    WatchedPerceiver watched(p, {});
    int apart_frames = 0;
    int tracked_frames = 0;
    for (int episode = 1; episode <= 5; ++episode) {
      EXPECT_TRUE(pixels.Reset().ok());
      watched.BeginEpisode();
      babbler.BeginEpisode();
      std::vector<std::optional<int>> first_apart(4), first_tracked(4);
      for (int step = 0;; ++step) {
        watched.Observe(pixels.frame());
        auto truth = client_->GetGroundTruth(world);
        EXPECT_TRUE(truth.ok()) << truth.status().message();
        for (int i = 0; i < truth->objects_size() && i < 4; ++i) {
          const pong::v1::TrueObject& o = truth->objects(i);
          if (o.name() == "obstacle") continue;
          if (!StandsApart(*truth, o, 300)) continue;
          const Box b = BoxOf(o);
          if (!first_apart[i]) first_apart[i] = step;
          ++apart_frames;
          if (TrackedAsObject(p, b)) {
            ++tracked_frames;
            if (!first_tracked[i]) first_tracked[i] = step;
          }
        }
        if (pixels.episode_over()) break;
        EXPECT_TRUE(pixels.Step(babbler.Next(Babbler::TrackingActions(), rebabble)).ok());
      }
      for (size_t i = 0; i < first_apart.size(); ++i) {
        if (!first_apart[i]) continue;
        EXPECT_TRUE(first_tracked[i].has_value()) << "episode " << episode << " object " << i;
        if (first_tracked[i]) {
          EXPECT_LE(*first_tracked[i] - *first_apart[i], kWithinSteps)
              << "episode " << episode << " object " << i;
        }
      }
    }
    std::printf("tracked as a learned object on %d of %d frames apart\n", tracked_frames,
                apart_frames);
    EXPECT_GE(tracked_frames, 0.95 * apart_frames);
    EXPECT_FALSE(watched.notice().has_value()) << watched.notice()->what;
    return std::move(relearned).value();
  }

  std::optional<ServerProcess> server_;
  std::optional<Client> client_;
};

TEST_F(IterationNetTest, SecondPuckBecomesAnObject) {
  pong::v1::ScheduledChange change;
  change.set_episode(1);
  change.mutable_second_puck();
  auto p = Check(change);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->surface_variable_names(),
            (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p", "x_p2", "y_p2"}));
}

TEST_F(IterationNetTest, ObstacleBecomesBackground) {
  pong::v1::ScheduledChange change;
  change.set_episode(1);
  auto* o = change.mutable_obstacle();
  o->set_x(200);
  o->set_y(80);
  o->set_width(10);
  o->set_height(40);
  auto p = Check(change);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->surface_variable_names(), (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"}));
  EXPECT_EQ(p->background().CountOn(), 1200u + 10u * 40u);  // the walls and the block
  for (int y = 80; y < 120; ++y) {
    for (int x = 200; x < 210; ++x) EXPECT_TRUE(p->background().Get(x, y)) << x << "," << y;
  }
}

TEST_F(IterationNetTest, TallerPaddlesAreRelearned) {
  pong::v1::ScheduledChange change;
  change.set_episode(1);
  change.set_paddle_height(50);
  auto p = Check(change);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->surface_variable_names(), (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"}));
  for (const ObjectModel& object : p->objects()) {
    if (object.name == "l" || object.name == "r") {
      EXPECT_EQ(object.values[static_cast<size_t>(Percept::kArea)], 4 * 50) << object.name;
    }
  }
}

}  // namespace
}  // namespace bootstrap::perception
