#include "agent/perception/babbler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace bootstrap::perception {
namespace {

// Lengths of the runs of equal actions in `n` steps (the last run may be cut short).
std::vector<int> RunLengths(Babbler& b, std::span<const Action> actions, p2p::Rng& rng, int n) {
  std::vector<int> runs;
  Action last = b.Next(actions, rng);
  int len = 1;
  for (int i = 1; i < n; ++i) {
    const Action a = b.Next(actions, rng);
    if (a == last) {
      ++len;
    } else {
      runs.push_back(len);
      len = 1;
      last = a;
    }
  }
  return runs;
}

TEST(Babbler, HoldsScaleWithTheFrameHeight) {
  Babbler b(200, 0.125, 0.5);
  EXPECT_EQ(b.min_hold(), 25);
  EXPECT_EQ(b.max_hold(), 100);
  Babbler tiny(4, 0.125, 0.5);
  EXPECT_EQ(tiny.min_hold(), 1);
  EXPECT_EQ(tiny.max_hold(), 2);
}

TEST(Babbler, BackgroundPeriodNeverRestsAndHoldsAtLeastTheMinimum) {
  Babbler b(200, 0.125, 0.5);
  p2p::Rng rng(3);
  std::vector<Action> seen;
  seen.reserve(5000);
  for (int i = 0; i < 5000; ++i) seen.push_back(b.Next(Babbler::BackgroundActions(), rng));
  EXPECT_EQ(std::count(seen.begin(), seen.end(), Action::kSteady), 0);
  EXPECT_GT(std::count(seen.begin(), seen.end(), Action::kUp), 1500);
  EXPECT_GT(std::count(seen.begin(), seen.end(), Action::kDown), 1500);
  Babbler c(200, 0.125, 0.5);
  p2p::Rng rng2(3);
  // A change of action only happens after a whole hold (two holds may repeat an action).
  for (int len : RunLengths(c, Babbler::TrackingActions(), rng2, 5000)) EXPECT_GE(len, 25);
}

TEST(Babbler, TrackingPeriodUsesAllActions) {
  Babbler b(200, 0.125, 0.5);
  p2p::Rng rng(4);
  std::vector<Action> seen;
  seen.reserve(6000);
  for (int i = 0; i < 6000; ++i) seen.push_back(b.Next(Babbler::TrackingActions(), rng));
  for (Action a : {Action::kUp, Action::kDown, Action::kSteady}) {
    EXPECT_GT(std::count(seen.begin(), seen.end(), a), 1000);
  }
}

TEST(Babbler, EpisodeStartDrawsAfreshAndTheSameSeedRepeats) {
  Babbler a(200, 0.125, 0.5);
  Babbler b(200, 0.125, 0.5);
  p2p::Rng ra(9);
  p2p::Rng rb(9);
  for (int i = 0; i < 300; ++i) {
    if (i % 40 == 0) {
      a.BeginEpisode();
      b.BeginEpisode();
    }
    ASSERT_EQ(a.Next(Babbler::TrackingActions(), ra), b.Next(Babbler::TrackingActions(), rb));
  }
  // After BeginEpisode the next action consumes fresh draws.
  p2p::Rng before = ra;
  a.BeginEpisode();
  a.Next(Babbler::TrackingActions(), ra);
  EXPECT_NE(before, ra);
}

}  // namespace
}  // namespace bootstrap::perception
