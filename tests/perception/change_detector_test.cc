// ChangeDetector (change_detector.h) on hand-made evidence, and the whole chain (learned
// perceiver, evidence, detector) on worlds rendered in-process: no notice in many babbled
// episodes of the world perception learned (the false-alarm measurement behind the
// thresholds of docs/agent.md, "Representation iteration"), and a notice of the right kind
// soon after each scheduled change of docs/world.md.
#include "agent/perception/change_detector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <optional>
#include <vector>

#include "agent/perception/babbler.h"
#include "agent/perception/watched_perceiver.h"
#include "pong/common/rng.h"
#include "tests/perception/local_learning.h"

namespace bootstrap::perception {
namespace {

FrameEvidence Unclaimed(int support, bool is_static) {
  FrameEvidence e;
  e.unclaimed_tracker = 7;
  e.unclaimed_support = support;
  e.unclaimed_values = {150.5, 100.5, 16, 16};
  e.unclaimed_static = is_static;
  return e;
}

FrameEvidence Drifting(int object) {
  FrameEvidence e;
  e.drifting_object = object;
  e.drifting_percept = Percept::kArea;
  e.drifting_value = 80;
  e.learned_value = 120;
  return e;
}

TEST(ChangeDetectorTest, NoticesAnUnclaimedComponentAtTheThreshold) {
  ChangeDetector d({.unclaimed_frames = 5, .drift_frames = 3});
  d.BeginEpisode();
  for (int support = 1; support < 5; ++support) {
    EXPECT_FALSE(d.Observe(Unclaimed(support, false)).has_value()) << support;
  }
  const auto notice = d.Observe(Unclaimed(5, false));
  ASSERT_TRUE(notice.has_value());
  EXPECT_EQ(notice->signal, ChangeSignal::kNewObject);
  EXPECT_EQ(notice->frame, 4);
  EXPECT_EQ(notice->episode_frame, 4);
  EXPECT_NE(notice->what.find("moving"), std::string::npos) << notice->what;
  // Latched: later evidence changes nothing.
  EXPECT_FALSE(d.Observe(Unclaimed(9, true)).has_value());
  EXPECT_EQ(d.notice()->signal, ChangeSignal::kNewObject);
}

TEST(ChangeDetectorTest, AStaticUnclaimedComponentIsABackgroundChange) {
  ChangeDetector d({.unclaimed_frames = 2, .drift_frames = 3});
  d.BeginEpisode();
  EXPECT_FALSE(d.Observe(Unclaimed(1, true)).has_value());
  const auto notice = d.Observe(Unclaimed(2, true));
  ASSERT_TRUE(notice.has_value());
  EXPECT_EQ(notice->signal, ChangeSignal::kBackground);
}

TEST(ChangeDetectorTest, DriftMustLastConsecutiveFramesWithinAnEpisode) {
  ChangeDetector d({.unclaimed_frames = 5, .drift_frames = 3});
  d.BeginEpisode();
  EXPECT_FALSE(d.Observe(Drifting(1)).has_value());
  EXPECT_FALSE(d.Observe(Drifting(1)).has_value());
  EXPECT_FALSE(d.Observe(FrameEvidence{}).has_value());  // the run breaks
  EXPECT_FALSE(d.Observe(Drifting(1)).has_value());
  EXPECT_FALSE(d.Observe(Drifting(1)).has_value());
  d.BeginEpisode();  // so does an episode's end
  EXPECT_FALSE(d.Observe(Drifting(1)).has_value());
  EXPECT_FALSE(d.Observe(Drifting(2)).has_value());  // another object starts its own run
  EXPECT_FALSE(d.Observe(Drifting(2)).has_value());
  const auto notice = d.Observe(Drifting(2));
  ASSERT_TRUE(notice.has_value());
  EXPECT_EQ(notice->signal, ChangeSignal::kStaticDrift);
  EXPECT_EQ(notice->episode_frame, 3);
  EXPECT_EQ(notice->frame, 8);
}

TEST(ChangeDetectorTest, BadConfigIsRefused) {
  EXPECT_FALSE((ChangeDetectorConfig{.unclaimed_frames = 0, .drift_frames = 1}).Validate().ok());
  EXPECT_FALSE((ChangeDetectorConfig{.unclaimed_frames = 1, .drift_frames = 0}).Validate().ok());
  EXPECT_TRUE(ChangeDetectorConfig{}.Validate().ok());
}

// Babbles `episodes` episodes of `world` through a WatchedPerceiver over `perceiver`; returns
// the notice, with the episode (1-based) it came in, and the longest unclaimed support and
// drift run seen before it.
struct Watch {
  std::optional<ChangeNotice> notice;
  int episode = 0;
  int longest_unclaimed = 0;
  int longest_drift = 0;
};

Watch Babble(pong::world::World& world, LearnedPerceiver& perceiver, int episodes, uint64_t seed) {
  WatchedPerceiver watched(perceiver, {});
  Babbler babbler(world.config().height, 0.125, 0.5);
  p2p::Rng rng(seed);
  Watch watch;
  for (int episode = 1; episode <= episodes && !watch.notice; ++episode) {
    world.Reset();
    watched.BeginEpisode();
    babbler.BeginEpisode();
    int drift = 0;
    while (true) {
      watched.Observe(world.Render());
      const FrameEvidence e = perceiver.Evidence();
      if (!watched.notice()) {
        watch.longest_unclaimed = std::max(watch.longest_unclaimed, e.unclaimed_support);
        drift = e.drifting_object >= 0 ? drift + 1 : 0;
        watch.longest_drift = std::max(watch.longest_drift, drift);
      } else {
        watch.notice = watched.notice();
        watch.episode = episode;
        break;
      }
      if (world.state().terminated || world.state().truncated) break;
      world.Step(babbler.Next(Babbler::TrackingActions(), rng));
    }
  }
  return watch;
}

TEST(ChangeDetectorTest, TheLearnedWorldRaisesNoNotice) {
  int longest_unclaimed = 0;
  int longest_drift = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    auto learned = test_support::LearnLocally({}, seed);
    ASSERT_NE(learned.perceiver, nullptr);
    const Watch watch = Babble(learned.world, *learned.perceiver, 40, seed + 100);
    EXPECT_FALSE(watch.notice.has_value()) << "seed " << seed << ": " << watch.notice->what;
    longest_unclaimed = std::max(longest_unclaimed, watch.longest_unclaimed);
    longest_drift = std::max(longest_drift, watch.longest_drift);
  }
  std::printf(
      "default world, 6 x 40 episodes: longest unclaimed support %d frames, longest "
      "drift run %d frames\n",
      longest_unclaimed, longest_drift);
  EXPECT_LT(longest_unclaimed, ChangeDetectorConfig{}.unclaimed_frames);
  EXPECT_LT(longest_drift, ChangeDetectorConfig{}.drift_frames);
}

// Learns on the default world, then babbles a world with `change` from its first episode.
Watch WatchChange(const pong::world::ScheduledChange& change, uint64_t seed) {
  auto learned = test_support::LearnLocally({}, seed);
  P2P_CHECK(learned.perceiver != nullptr);
  pong::world::WorldConfig config;
  config.changes.push_back(change);
  pong::world::World world = pong::world::World::Create(config, seed).value();
  return Babble(world, *learned.perceiver, 5, seed + 100);
}

TEST(ChangeDetectorTest, EachChangeIsNoticedInItsFirstEpisode) {
  pong::world::ScheduledChange puck;
  puck.kind = pong::world::ChangeKind::kSecondPuck;
  pong::world::ScheduledChange obstacle;
  obstacle.kind = pong::world::ChangeKind::kObstacle;
  obstacle.x = 200;
  obstacle.y = 40;
  obstacle.width = 10;
  obstacle.height = 30;
  pong::world::ScheduledChange taller;
  taller.kind = pong::world::ChangeKind::kPaddleHeight;
  taller.paddle_height = 50;
  pong::world::ScheduledChange shorter = taller;
  shorter.paddle_height = 20;
  // Taller paddles (area 200) are beyond re-identification: unclaimed, and static while
  // babbling holds them against a wall; shorter ones (area 80) are re-identified, and drift.
  const std::pair<pong::world::ScheduledChange, std::vector<ChangeSignal>> cases[] = {
      {puck, {ChangeSignal::kNewObject}},
      {obstacle, {ChangeSignal::kBackground}},
      {taller, {ChangeSignal::kNewObject, ChangeSignal::kBackground}},
      {shorter, {ChangeSignal::kStaticDrift}},
  };
  for (const auto& [change, signals] : cases) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const Watch watch = WatchChange(change, seed);
      ASSERT_TRUE(watch.notice.has_value()) << static_cast<int>(change.kind) << " seed " << seed;
      EXPECT_EQ(watch.episode, 1) << watch.notice->what;
      EXPECT_NE(std::find(signals.begin(), signals.end(), watch.notice->signal), signals.end())
          << watch.notice->what;
      std::printf("%s after %d frames: %s\n", ChangeSignalName(watch.notice->signal).c_str(),
                  watch.notice->episode_frame, watch.notice->what.c_str());
    }
  }
}

// Relearning on a world with two pucks: count_instances makes them two objects, p and p2;
// without it they are one object to the agent (their static percepts agree).
TEST(ChangeDetectorTest, RelearningCountsTwoPucks) {
  pong::world::WorldConfig config;
  pong::world::ScheduledChange puck;
  puck.kind = pong::world::ChangeKind::kSecondPuck;
  config.changes.push_back(puck);
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    PerceptionConfig counting;
    counting.count_instances = true;
    auto learned = test_support::LearnLocally(config, seed, counting);
    ASSERT_NE(learned.perceiver, nullptr);
    std::vector<std::string> names = learned.perceiver->surface_variable_names();
    EXPECT_EQ(names, (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p", "x_p2", "y_p2"}))
        << "seed " << seed;
    auto one = test_support::LearnLocally(config, seed);
    ASSERT_NE(one.perceiver, nullptr);
    EXPECT_EQ(one.perceiver->surface_variable_names(),
              (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"}));
  }
  // On the default world counting changes nothing.
  PerceptionConfig counting;
  counting.count_instances = true;
  EXPECT_EQ(test_support::LearnLocally({}, 1, counting).perceiver->surface_variable_names(),
            test_support::LearnLocally({}, 1).perceiver->surface_variable_names());
}

}  // namespace
}  // namespace bootstrap::perception
