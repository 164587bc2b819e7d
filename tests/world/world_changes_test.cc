// Scheduled changes of the world (docs/world.md, "Scheduled changes"): a second puck, an
// obstacle, a new paddle height; each from its episode on, rendered exactly as the ground
// truth lists the objects, deterministic, and pinned by a golden hash.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "pong/common/rng.h"
#include "server/world/world.h"
#include "tests/world/world_helpers.h"

namespace pong::world {
namespace {

ScheduledChange SecondPuck(int episode) {
  ScheduledChange c;
  c.kind = ChangeKind::kSecondPuck;
  c.episode = episode;
  return c;
}

ScheduledChange Obstacle(int episode, int x, int y, int width, int height) {
  ScheduledChange c;
  c.kind = ChangeKind::kObstacle;
  c.episode = episode;
  c.x = x;
  c.y = y;
  c.width = width;
  c.height = height;
  return c;
}

ScheduledChange PaddleHeight(int episode, int height) {
  ScheduledChange c;
  c.kind = ChangeKind::kPaddleHeight;
  c.episode = episode;
  c.paddle_height = height;
  return c;
}

using test_support::MakeWorld;
using test_support::RoundPx;

// Pixels where `frame` differs from the walls plus the rectangles of World::Objects() (the
// pucks rounded to the nearest pixel).
int MismatchesWithTruth(const World& world, const p2p::BitFrame& frame) {
  const WorldConfig& c = world.config();
  const std::vector<ObjectTruth> objects = world.Objects();
  int mismatches = 0;
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      bool on = y < c.wall_thickness || y >= c.height - c.wall_thickness;
      for (const ObjectTruth& o : objects) {
        const int ox = RoundPx(o.x);
        const int oy = RoundPx(o.y);
        on = on || (x >= ox && x < ox + o.width && y >= oy && y < oy + o.height);
      }
      mismatches += frame.Get(x, y) != on;
    }
  }
  return mismatches;
}

std::vector<std::string> Names(const World& world) {
  std::vector<std::string> names;
  for (const ObjectTruth& o : world.Objects()) names.emplace_back(o.name);
  return names;
}

// Plays `episodes` episodes with a sticky random script, checking every frame against the
// ground truth; returns the names of the objects in each episode.
std::vector<std::vector<std::string>> PlayAndCheck(World& world, int episodes) {
  p2p::Rng script(11);
  p2p::BitFrame frame;
  std::vector<std::vector<std::string>> names;
  for (int e = 0; e < episodes; ++e) {
    world.Reset();
    names.push_back(Names(world));
    world.Render(frame);
    EXPECT_EQ(MismatchesWithTruth(world, frame), 0) << "episode " << e + 1 << " start";
    Action action = Action::kSteady;
    int hold = 0;
    while (!world.episode_over()) {
      if (hold-- == 0) {
        action = static_cast<Action>(script.UniformInt(kNumActions));
        hold = static_cast<int>(script.UniformInt(20));
      }
      world.Step(action);
      world.Render(frame);
      EXPECT_EQ(MismatchesWithTruth(world, frame), 0)
          << "episode " << e + 1 << " step " << world.state().step;
    }
  }
  return names;
}

TEST(WorldChanges, EachChangeHoldsFromItsEpisodeOn) {
  WorldConfig c;
  c.changes = {SecondPuck(2), Obstacle(3, 60, 30, 10, 20), PaddleHeight(4, 50)};
  World world = MakeWorld(c);
  const auto names = PlayAndCheck(world, 5);
  using V = std::vector<std::string>;
  EXPECT_EQ(names[0], (V{"left_paddle", "right_paddle", "puck"}));
  EXPECT_EQ(names[1], (V{"left_paddle", "right_paddle", "puck", "puck2"}));
  EXPECT_EQ(names[2], (V{"left_paddle", "right_paddle", "puck", "puck2", "obstacle"}));
  EXPECT_EQ(names[4], names[2]);
  EXPECT_EQ(world.Objects()[0].height, 50);
  EXPECT_EQ(world.state().paddle_height, 50);
}

TEST(WorldChanges, SecondPuckStartsOppositeAndEitherPuckLeavingEndsTheEpisode) {
  WorldConfig c;
  c.changes = {SecondPuck(1)};
  World world = MakeWorld(c);
  world.Reset();
  const WorldState& s = world.state();
  EXPECT_TRUE(s.second_puck);
  EXPECT_EQ(s.puck2_x, s.puck_x);
  EXPECT_EQ(s.puck2_vx, -s.puck_vx);
  EXPECT_LT(std::abs(s.puck2_vy), c.puck_vy_max);
  // The paddles go up and away: the pucks, launched symmetrically, leave together.
  int hits = 0;
  while (!world.episode_over()) hits += world.Step(Action::kUp).reward > 0;
  EXPECT_TRUE(world.state().terminated);
  const auto out = [&](double x) { return x + c.puck_size <= 0 || x >= c.width; };
  EXPECT_TRUE(out(s.puck_x) && out(s.puck2_x));
  EXPECT_EQ(hits, 0);
  EXPECT_EQ(world.state().hits, hits);
}

TEST(WorldChanges, PuckBouncesOffTheObstacleAndTheBackgroundHoldsIt) {
  WorldConfig c;
  c.changes = {Obstacle(2, 200, 80, 10, 40)};
  World world = MakeWorld(c);
  world.Reset();
  p2p::BitFrame background;
  world.RenderBackground(background);
  EXPECT_EQ(background.CountOn(), 1200u);
  world.Reset();
  world.RenderBackground(background);
  EXPECT_EQ(background.CountOn(), 1200u + 400u);
  // The puck moving right at the block's rows bounces back off its left face.
  WorldState& s = world.mutable_state();
  s.puck_x = 194;
  s.puck_y = 90;
  s.puck_vx = 3;
  s.puck_vy = 0;
  world.Step(Action::kSteady);
  EXPECT_DOUBLE_EQ(s.puck_x, 2 * (200 - 4) - 197.0);
  EXPECT_EQ(s.puck_vx, -3);
  // From above, it bounces off the top face.
  s.puck_x = 203;
  s.puck_y = 75;
  s.puck_vx = 0.5;
  s.puck_vy = 2;
  world.Step(Action::kSteady);
  EXPECT_DOUBLE_EQ(s.puck_y, 2 * (80 - 4) - 77.0);
  EXPECT_EQ(s.puck_vy, -2);
}

TEST(WorldChanges, RedrawnRowsHoldEveryRowThatChanged) {
  // A second puck, an obstacle coming into the field and the paddles' height changing, each
  // from its episode on: what Render redraws still holds every row that changed.
  WorldConfig c;
  c.max_steps = 80;
  c.changes = {SecondPuck(2), Obstacle(3, 60, 30, 10, 20), PaddleHeight(4, 50)};
  World world = MakeWorld(c, 9);
  world.Reset();
  ASSERT_NO_FATAL_FAILURE(test_support::ExpectRedrawnRowsHoldTheChanges(world, 1200, 4));
  EXPECT_GE(world.state().episode, 5) << "every change came";
}

TEST(WorldChanges, SameSeedSameRunAndNoChangeBeforeItsEpisode) {
  WorldConfig plain;
  WorldConfig changed;
  changed.changes = {SecondPuck(3), PaddleHeight(3, 20)};
  World a = MakeWorld(plain, 5);
  World b = MakeWorld(changed, 5);
  World b2 = MakeWorld(changed, 5);
  p2p::BitFrame fa, fb, fb2;
  for (int e = 1; e <= 4; ++e) {
    a.Reset();
    b.Reset();
    b2.Reset();
    for (int t = 0; t < 300 && !b.episode_over(); ++t) {
      const auto action = static_cast<Action>(t / 25 % 3);
      if (!a.episode_over()) a.Step(action);
      b.Step(action);
      b2.Step(action);
      a.Render(fa);
      b.Render(fb);
      b2.Render(fb2);
      ASSERT_EQ(fb, fb2) << "episode " << e << " step " << t;
      if (e < 3) {
        ASSERT_EQ(fa, fb) << "episode " << e << " step " << t;
      }
    }
    while (!a.episode_over()) a.Step(Action::kSteady);
    while (!b.episode_over()) {
      b.Step(Action::kSteady);
      b2.Step(Action::kSteady);
    }
  }
}

TEST(WorldChanges, BadChangesAreRefusedNamingTheChange) {
  auto message = [](std::vector<ScheduledChange> changes) {
    WorldConfig c;
    c.changes = std::move(changes);
    return c.Validate().message();
  };
  EXPECT_NE(message({SecondPuck(0)}).find("changes[0].episode = 0"), std::string::npos);
  EXPECT_NE(message({SecondPuck(1), SecondPuck(2)}).find("changes[1] repeats a kind"),
            std::string::npos);
  EXPECT_NE(message({PaddleHeight(1, 2)}).find("changes[0].paddle_height = 2"), std::string::npos);
  EXPECT_NE(message({Obstacle(1, 5, 30, 10, 10)}).find("changes[0] obstacle"), std::string::npos);
  EXPECT_NE(message({Obstacle(1, 145, 95, 10, 10)}).find("covers the puck's start"),
            std::string::npos);
  EXPECT_TRUE(WorldConfig{}.Validate().ok());
}

// The golden hash of a world with all three changes (the hash of world_test.cc's WorldGolden,
// FNV-1a over 2,000 frames and outcomes, the same action script).
TEST(WorldChangesGolden, AllThreeChangesHash) {
  WorldConfig c;
  c.puck_vy_max = 2.0;
  c.changes = {SecondPuck(2), Obstacle(3, 100, 40, 12, 30), PaddleHeight(4, 44)};
  World world = MakeWorld(c, 20081);
  p2p::Rng script(p2p::DeriveSeed(20081, "golden/actions"));
  uint64_t hash = 0xcbf29ce484222325ULL;
  auto add = [&hash](uint8_t b) {
    hash ^= b;
    hash *= 0x100000001b3ULL;
  };
  p2p::BitFrame frame;
  Action action = Action::kSteady;
  uint64_t hold = 0;
  int episodes = 0;
  for (int f = 0; f < 2000; ++f) {
    if (!world.started() || world.episode_over()) {
      world.Reset();
      ++episodes;
      world.Render(frame);
      for (uint8_t b : frame.bytes()) add(b);
      continue;
    }
    if (hold == 0) {
      action = static_cast<Action>(script.UniformInt(kNumActions));
      hold = 1 + script.UniformInt(20);
    }
    --hold;
    const StepOutcome out = world.Step(action);
    world.Render(frame);
    for (uint8_t b : frame.bytes()) add(b);
    add(static_cast<uint8_t>(out.reward + 1));
    add(static_cast<uint8_t>(out.terminated));
    add(static_cast<uint8_t>(out.truncated));
  }
  EXPECT_GT(episodes, 4);
  EXPECT_EQ(world.Objects().size(), 5u);
  constexpr uint64_t kExpected = 0x658994d04bff2c27ULL;
  EXPECT_EQ(hash, kExpected) << "golden hash is now 0x" << std::hex << hash;
}

}  // namespace
}  // namespace pong::world
