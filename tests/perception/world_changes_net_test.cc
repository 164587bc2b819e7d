// The agent's trackers on worlds that change (docs/world.md, "Scheduled changes"), over the
// real pong-server started with --ground-truth. Perception is learned on the world without
// changes; then the same world with one change at episode 2 is played with babbling, and the
// ground truth says where the new objects are. Claim, per change kind: from the first frame
// on which the new object stands apart from every other object, a live tracker sits on it
// (centroid within 0.5 px of the true centre of its pixels, and for the clean components, the
// true area) within kWithinSteps steps, and keeps one on it on at least 95% of those frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "agent/perception/babbler.h"
#include "agent/perception/learning_period.h"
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

constexpr int kWithinSteps = 2;

bool Tracked(const LearnedPerceiver& p, const Box& b) {
  for (const Tracker& t : p.trackers()) {
    if (t.missed_steps() != 0) continue;
    if (std::abs(t.values()[0] - b.cx()) <= 0.5 && std::abs(t.values()[1] - b.cy()) <= 0.5 &&
        t.clean_area() == b.w * b.h) {
      return true;
    }
  }
  return false;
}

class WorldChangesNetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_.emplace(pong::testing::StartServer({"--ground-truth"}));
    client_.emplace(pong::testing::Connect(*server_));
  }

  // Learns on the world without `change`, then plays 6 episodes of the world with `change` at
  // episode 2 and checks the objects named `names` (ground truth) as the file comment says.
  void Check(const pong::v1::ScheduledChange& change, const std::vector<std::string>& names) {
    const uint64_t seed = 5;
    auto plain = client_->CreateWorld({}, seed);
    ASSERT_TRUE(plain.ok()) << plain.status().message();
    p2p::Rng babble(p2p::DeriveSeed(seed, "agent"));
    runtime::ClientWorld pixels(*client_, plain->world_id());
    auto learned = LearnPerception(pixels, babble);
    ASSERT_TRUE(learned.ok()) << learned.status().message();
    LearnedPerceiver& p = **learned;
    ASSERT_EQ(p.objects().size(), 3u);

    pong::v1::WorldConfig overrides;
    *overrides.add_changes() = change;
    auto changed = client_->CreateWorld(overrides, seed);
    ASSERT_TRUE(changed.ok()) << changed.status().message();
    const uint64_t world = changed->world_id();
    runtime::ClientWorld changed_pixels(*client_, world);
    Babbler babbler(200, 0.125, 0.5);
    int apart_frames = 0;
    int tracked_frames = 0;
    for (int episode = 1; episode <= 6; ++episode) {
      const p2p::Status reset = changed_pixels.Reset();
      ASSERT_TRUE(reset.ok()) << reset.message();
      p.BeginEpisode();
      babbler.BeginEpisode();
      std::optional<int> first_apart;
      std::optional<int> first_tracked;
      for (int step = 0;; ++step) {
        p.Observe(changed_pixels.frame());
        auto truth = client_->GetGroundTruth(world);
        ASSERT_TRUE(truth.ok()) << truth.status().message();
        const int expected_objects = episode >= 2 ? 3 + (names[0] != "left_paddle") : 3;
        ASSERT_EQ(truth->objects_size(), expected_objects) << truth->ShortDebugString();
        for (const pong::v1::TrueObject& o : truth->objects()) {
          bool wanted = false;
          for (const std::string& n : names) wanted = wanted || o.name() == n;
          if (!wanted || episode < 2) continue;
          if (!StandsApart(*truth, o, 300)) continue;
          const Box b = BoxOf(o);
          if (!first_apart) first_apart = step;
          ++apart_frames;
          if (Tracked(p, b)) {
            ++tracked_frames;
            if (!first_tracked) first_tracked = step;
          }
        }
        if (changed_pixels.episode_over()) break;
        const p2p::Status stepped =
            changed_pixels.Step(babbler.Next(Babbler::TrackingActions(), babble));
        ASSERT_TRUE(stepped.ok()) << stepped.message();
      }
      if (episode >= 2) {
        ASSERT_TRUE(first_apart.has_value()) << "episode " << episode;
        ASSERT_TRUE(first_tracked.has_value()) << "episode " << episode;
        EXPECT_LE(*first_tracked - *first_apart, kWithinSteps) << "episode " << episode;
      }
    }
    std::printf("%s: tracked on %d of %d frames apart\n", names[0].c_str(), tracked_frames,
                apart_frames);
    EXPECT_GE(tracked_frames, 0.95 * apart_frames);
  }

  std::optional<ServerProcess> server_;
  std::optional<Client> client_;
};

TEST_F(WorldChangesNetTest, SecondPuckIsTracked) {
  pong::v1::ScheduledChange change;
  change.set_episode(2);
  change.mutable_second_puck();
  Check(change, {"puck2"});
}

TEST_F(WorldChangesNetTest, ObstacleIsTracked) {
  pong::v1::ScheduledChange change;
  change.set_episode(2);
  change.mutable_obstacle()->set_x(200);
  change.mutable_obstacle()->set_y(40);
  change.mutable_obstacle()->set_width(10);
  change.mutable_obstacle()->set_height(30);
  Check(change, {"obstacle"});
}

TEST_F(WorldChangesNetTest, TallerPaddlesAreTracked) {
  pong::v1::ScheduledChange change;
  change.set_episode(2);
  change.set_paddle_height(50);
  Check(change, {"left_paddle", "right_paddle"});
}

}  // namespace
}  // namespace bootstrap::perception
