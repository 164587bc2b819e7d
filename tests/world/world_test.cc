// Unit tests of the Pong world (docs/world.md): physics, rendering, config validation,
// determinism, noise, options, and the golden hash that pins the world's behaviour.

#include "server/world/world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "server/world/world_config.h"
#include "tests/world/world_helpers.h"

namespace pong::world {
namespace {

using test_support::MakeWorld;
using test_support::RoundPx;

World MakeResetWorld(const WorldConfig& config = {}, uint64_t seed = 7) {
  World world = MakeWorld(config, seed);
  world.Reset();
  return world;
}

// An independent per-pixel reference of what a noiseless frame must show for `state`.
bool ExpectedPixel(const WorldConfig& c, const WorldState& s, int x, int y) {
  if (y < c.wall_thickness || y >= c.height - c.wall_thickness) return true;
  const bool paddle_rows = y >= s.paddle_y && y < s.paddle_y + c.paddle_height;
  const int left = c.paddle_margin;
  const int right = c.width - c.paddle_margin - c.paddle_width;
  if (paddle_rows && x >= left && x < left + c.paddle_width) return true;
  if (paddle_rows && x >= right && x < right + c.paddle_width) return true;
  const int px = RoundPx(s.puck_x);
  const int py = RoundPx(s.puck_y);
  return x >= px && x < px + c.puck_size && y >= py && y < py + c.puck_size;
}

// Pixels where `frame` differs from the reference for `state`.
int CountMismatches(const WorldConfig& c, const WorldState& s, const p2p::BitFrame& frame) {
  EXPECT_EQ(frame.width(), c.width);
  EXPECT_EQ(frame.height(), c.height);
  int mismatches = 0;
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) mismatches += frame.Get(x, y) != ExpectedPixel(c, s, x, y);
  }
  return mismatches;
}

// Moves the paddles towards the puck: a policy that never misses at the default speeds.
Action Track(const World& world) {
  const WorldConfig& c = world.config();
  const WorldState& s = world.state();
  const double puck = s.puck_y + c.puck_size / 2.0;
  const double paddle = s.paddle_y + c.paddle_height / 2.0;
  if (puck < paddle - c.paddle_speed) return Action::kUp;
  if (puck > paddle + c.paddle_speed) return Action::kDown;
  return Action::kSteady;
}

// Puts the puck one pixel before the right paddle's face, its rows centred on the paddle.
void AimAtRightPaddle(World& world, double vy = 0.0) {
  const WorldConfig& c = world.config();
  WorldState& s = world.mutable_state();
  s.puck_x = c.right_paddle_x() - c.puck_size - 1;
  s.puck_y = s.paddle_y + (c.paddle_height - c.puck_size) / 2.0;
  s.puck_vx = c.puck_speed_x;
  s.puck_vy = vy;
}

// Puts the puck one pixel before the left paddle's face, its rows centred on the paddle.
void AimAtLeftPaddle(World& world, double vy = 0.0) {
  const WorldConfig& c = world.config();
  WorldState& s = world.mutable_state();
  s.puck_x = c.left_paddle_x() + c.paddle_width + 1;
  s.puck_y = s.paddle_y + (c.paddle_height - c.puck_size) / 2.0;
  s.puck_vx = -c.puck_speed_x;
  s.puck_vy = vy;
}

// Steps `action` until the episode ends; returns the outcomes in order.
std::vector<StepOutcome> RunUntilOver(World& world, Action action) {
  std::vector<StepOutcome> outcomes;
  while (!world.episode_over()) outcomes.push_back(world.Step(action));
  return outcomes;
}

// ---------------------------------------------------------------------------------------------
// Hits, misses, walls.

TEST(WorldPhysics, RightPaddleHitGivesPlusOneAndReversesVx) {
  World world = MakeResetWorld();
  AimAtRightPaddle(world, 0.25);
  const StepOutcome out = world.Step(Action::kSteady);
  EXPECT_EQ(out.reward, 1.0);
  EXPECT_FALSE(out.terminated);
  EXPECT_FALSE(out.truncated);
  EXPECT_EQ(world.state().puck_vx, -3.0);
  EXPECT_EQ(world.state().puck_vy, 0.25);  // no english by default
  EXPECT_EQ(world.state().hits, 1);
  // Reflected about the face (282 = 286 - 4): 281 + 3 = 284 -> 280.
  EXPECT_DOUBLE_EQ(world.state().puck_x, 280.0);
  // The next steps move it away again and give nothing.
  EXPECT_EQ(world.Step(Action::kSteady).reward, 0.0);
  EXPECT_DOUBLE_EQ(world.state().puck_x, 277.0);
}

TEST(WorldPhysics, LeftPaddleHitGivesPlusOneAndReversesVx) {
  World world = MakeResetWorld();
  AimAtLeftPaddle(world, -0.25);
  const StepOutcome out = world.Step(Action::kSteady);
  EXPECT_EQ(out.reward, 1.0);
  EXPECT_FALSE(out.terminated);
  EXPECT_EQ(world.state().puck_vx, 3.0);
  EXPECT_EQ(world.state().puck_vy, -0.25);
  EXPECT_EQ(world.state().hits, 1);
  // Reflected about the face (14 = 10 + 4): 15 - 3 = 12 -> 16.
  EXPECT_DOUBLE_EQ(world.state().puck_x, 16.0);
}

TEST(WorldPhysics, HitNeedsOnlyOneOverlappingRow) {
  const WorldConfig c;
  struct Case {
    int puck_row_from_paddle_top;
    bool hit;
  };
  const Case cases[] = {
      {-c.puck_size, false},        // bottom puck row just above the paddle
      {-c.puck_size + 1, true},     // one row overlaps the paddle's top row
      {c.paddle_height - 1, true},  // one row overlaps the paddle's bottom row
      {c.paddle_height, false},     // top puck row just below the paddle
  };
  for (const Case& k : cases) {
    for (bool right : {true, false}) {
      World world = MakeResetWorld(c);
      right ? AimAtRightPaddle(world) : AimAtLeftPaddle(world);
      world.mutable_state().puck_y = world.state().paddle_y + k.puck_row_from_paddle_top;
      const StepOutcome out = world.Step(Action::kSteady);
      EXPECT_EQ(out.reward, k.hit ? 1.0 : 0.0)
          << "row offset " << k.puck_row_from_paddle_top << (right ? " right" : " left");
      EXPECT_EQ(world.state().puck_vx, (k.hit == right ? -1.0 : 1.0) * c.puck_speed_x);
    }
  }
}

TEST(WorldPhysics, RightMissGivesMinusOneAndTerminates) {
  World world = MakeResetWorld();
  AimAtRightPaddle(world);
  world.mutable_state().puck_y = 20;  // far above the paddle (rows 85-114)
  const std::vector<StepOutcome> outcomes = RunUntilOver(world, Action::kSteady);
  ASSERT_FALSE(outcomes.empty());
  // 281 + 3k: the first rounded column >= 300 is 302, after 7 steps.
  EXPECT_EQ(outcomes.size(), 7u);
  for (size_t i = 0; i + 1 < outcomes.size(); ++i) {
    EXPECT_EQ(outcomes[i].reward, 0.0) << "step " << i;
    EXPECT_FALSE(outcomes[i].terminated) << "step " << i;
  }
  EXPECT_EQ(outcomes.back().reward, -1.0);
  EXPECT_TRUE(outcomes.back().terminated);
  EXPECT_FALSE(outcomes.back().truncated);
  EXPECT_TRUE(world.state().terminated);
  EXPECT_EQ(world.state().puck_vx, 3.0);  // it passed the paddle without bouncing
  EXPECT_EQ(world.state().hits, 0);
  // Terminated exactly when no puck pixel is left in the frame.
  p2p::BitFrame frame;
  world.Render(frame);
  EXPECT_EQ(frame.CountOn(), 4u * 300u + 2u * 4u * 30u);
}

TEST(WorldPhysics, LeftMissGivesMinusOneAndTerminates) {
  World world = MakeResetWorld();
  AimAtLeftPaddle(world);
  world.mutable_state().puck_y = 160;  // far below the paddle (rows 85-114)
  const std::vector<StepOutcome> outcomes = RunUntilOver(world, Action::kSteady);
  // 15 - 3k: the rounded column + 4 <= 0 first at -6, after 7 steps.
  EXPECT_EQ(outcomes.size(), 7u);
  for (size_t i = 0; i + 1 < outcomes.size(); ++i) EXPECT_EQ(outcomes[i].reward, 0.0);
  EXPECT_EQ(outcomes.back().reward, -1.0);
  EXPECT_TRUE(outcomes.back().terminated);
  EXPECT_FALSE(outcomes.back().truncated);
  EXPECT_TRUE(world.episode_over());
}

TEST(WorldPhysics, TopWallBounceReversesVy) {
  World world = MakeResetWorld();
  WorldState& s = world.mutable_state();
  s.puck_y = 3;
  s.puck_vy = -2;
  const StepOutcome out = world.Step(Action::kSteady);
  EXPECT_EQ(out.reward, 0.0);
  EXPECT_EQ(world.state().puck_vy, 2.0);
  EXPECT_DOUBLE_EQ(world.state().puck_y, 3.0);  // 1 reflected about row 2
  EXPECT_EQ(world.state().puck_vx, 3.0);        // vx untouched
}

TEST(WorldPhysics, BottomWallBounceReversesVy) {
  World world = MakeResetWorld();
  WorldState& s = world.mutable_state();
  s.puck_y = 193;
  s.puck_vy = 2;
  const StepOutcome out = world.Step(Action::kSteady);
  EXPECT_EQ(out.reward, 0.0);
  EXPECT_EQ(world.state().puck_vy, -2.0);
  EXPECT_DOUBLE_EQ(world.state().puck_y, 193.0);  // 195 reflected about 194 = 198 - 4
}

TEST(WorldPhysics, PuckNeverOverlapsTheWalls) {
  // Steep puck, many steps: every frame must match the reference, so no puck pixel ever
  // lands on a wall row (a wall pixel would otherwise be "missing" from the reference).
  World world = MakeResetWorld();
  WorldState& s = world.mutable_state();
  s.puck_vx = 0;  // bounce between the walls forever
  s.puck_vy = 2.7;
  p2p::BitFrame frame;
  int bounces = 0;
  for (int i = 0; i < 500; ++i) {
    const double vy = world.state().puck_vy;
    world.Step(Action::kSteady);
    bounces += world.state().puck_vy != vy;
    EXPECT_GE(world.state().puck_y, 2.0);
    EXPECT_LE(world.state().puck_y, 194.0);
    world.Render(frame);
    ASSERT_EQ(CountMismatches(world.config(), world.state(), frame), 0) << "step " << i;
  }
  EXPECT_EQ(bounces, 7);  // 500 x 2.7 px over a 192 px high field
}

// ---------------------------------------------------------------------------------------------
// Episodes, paddles, reset.

TEST(WorldEpisode, Step1000TruncatesNotTerminates) {
  World world = MakeResetWorld();
  for (int step = 1; step <= 1000; ++step) {
    const StepOutcome out = world.Step(Track(world));
    ASSERT_FALSE(out.terminated) << "the tracking policy missed at step " << step;
    ASSERT_EQ(out.truncated, step == 1000) << "step " << step;
  }
  EXPECT_TRUE(world.state().truncated);
  EXPECT_FALSE(world.state().terminated);
  EXPECT_TRUE(world.episode_over());
  EXPECT_EQ(world.state().step, 1000);
  EXPECT_GT(world.state().hits, 10);
}

TEST(WorldEpisode, MaxStepsIsConfigurable) {
  WorldConfig c;
  c.max_steps = 5;
  World world = MakeResetWorld(c);
  for (int step = 1; step <= 5; ++step) EXPECT_EQ(world.Step(Action::kSteady).truncated, step == 5);
}

TEST(WorldEpisodeDeathTest, StepOnFinishedOrUnstartedEpisodeAborts) {
  World fresh = MakeWorld();
  EXPECT_DEATH(fresh.Step(Action::kSteady), "episode in progress");
  WorldConfig c;
  c.max_steps = 1;
  World world = MakeResetWorld(c);
  world.Step(Action::kSteady);
  ASSERT_TRUE(world.episode_over());
  EXPECT_DEATH(world.Step(Action::kSteady), "episode in progress");
}

TEST(WorldEpisode, PaddlesStopAtTheWalls) {
  World world = MakeResetWorld();
  world.mutable_state().puck_vx = 0;  // keep the episode going
  EXPECT_EQ(world.state().paddle_y, 85);
  for (int i = 0; i < 100; ++i) {
    const int before = world.state().paddle_y;
    world.Step(Action::kUp);
    EXPECT_EQ(world.state().paddle_y, std::max(before - 2, 2));
  }
  EXPECT_EQ(world.state().paddle_y, 2);  // just below the top wall (rows 0-1)
  p2p::BitFrame frame;
  world.Render(frame);
  EXPECT_EQ(CountMismatches(world.config(), world.state(), frame), 0);
  for (int i = 0; i < 100; ++i) {
    const int before = world.state().paddle_y;
    world.Step(Action::kDown);
    EXPECT_EQ(world.state().paddle_y, std::min(before + 2, 168));
  }
  EXPECT_EQ(world.state().paddle_y, 168);  // rows 168-197, just above the bottom wall
  world.Step(Action::kSteady);
  EXPECT_EQ(world.state().paddle_y, 168);
}

TEST(WorldEpisode, ResetCentresPuckAndPaddlesAndDrawsVyInRange) {
  World world = MakeWorld();
  std::set<double> distinct;
  double lo = 1;
  double hi = -1;
  constexpr int kResets = 2000;
  for (int i = 0; i < kResets; ++i) {
    if (i % 3 == 0 && world.started()) {
      // Resets must also restore everything a played episode changed.
      for (int k = 0; k < 20 && !world.episode_over(); ++k) world.Step(Action::kUp);
    }
    world.Reset();
    const WorldState& s = world.state();
    ASSERT_EQ(s.episode, i + 1);
    EXPECT_EQ(s.step, 0);
    EXPECT_EQ(s.hits, 0);
    EXPECT_FALSE(world.episode_over());
    EXPECT_EQ(s.puck_x, 148.0);  // columns 148-151 of 0-299
    EXPECT_EQ(s.puck_y, 98.0);   // rows 98-101 of 0-199
    EXPECT_EQ(s.puck_vx, 3.0);
    EXPECT_EQ(s.paddle_y, 85);  // rows 85-114
    ASSERT_GT(s.puck_vy, -0.5);
    ASSERT_LT(s.puck_vy, 0.5);
    distinct.insert(s.puck_vy);
    lo = std::min(lo, s.puck_vy);
    hi = std::max(hi, s.puck_vy);
  }
  EXPECT_EQ(distinct.size(), static_cast<size_t>(kResets));
  // Uniform over the whole range: with 2000 draws the extremes lie within 0.005 of the ends
  // with probability 1 - 2e-9.
  EXPECT_LT(lo, -0.495);
  EXPECT_GT(hi, 0.495);
}

TEST(WorldEpisode, ZeroVyMaxGivesHorizontalPuck) {
  WorldConfig c;
  c.puck_vy_max = 0;
  World world = MakeResetWorld(c);
  EXPECT_EQ(world.state().puck_vy, 0.0);
}

TEST(WorldEpisode, RandomXDirectionDrawsBothSigns) {
  WorldConfig c;
  c.random_x_direction = true;
  World world = MakeWorld(c);
  int left = 0;
  int right = 0;
  for (int i = 0; i < 400; ++i) {
    world.Reset();
    const double vx = world.state().puck_vx;
    ASSERT_EQ(std::abs(vx), 3.0);
    (vx < 0 ? left : right) += 1;
  }
  // Binomial(400, 0.5): outside [140, 260] with probability < 1e-9.
  EXPECT_GT(left, 140);
  EXPECT_GT(right, 140);
}

// ---------------------------------------------------------------------------------------------
// Rendering.

TEST(WorldRender, ResetFrameHasExactlyTheExpectedPixels) {
  World world = MakeResetWorld();
  p2p::BitFrame frame;
  world.Render(frame);
  ASSERT_EQ(frame.width(), 300);
  ASSERT_EQ(frame.height(), 200);
  ASSERT_EQ(frame.bytes().size(), 7500u);
  // Written out literally rather than from the config: the documented pixel positions
  // (docs/world.md).
  size_t expected_on = 0;
  for (int y = 0; y < 200; ++y) {
    for (int x = 0; x < 300; ++x) {
      const bool wall = y <= 1 || y >= 198;
      const bool paddle_rows = y >= 85 && y <= 114;
      const bool paddle = paddle_rows && ((x >= 10 && x <= 13) || (x >= 286 && x <= 289));
      const bool puck = x >= 148 && x <= 151 && y >= 98 && y <= 101;
      const bool on = wall || paddle || puck;
      expected_on += on;
      ASSERT_EQ(frame.Get(x, y), on) << "pixel (" << x << ", " << y << ")";
    }
  }
  EXPECT_EQ(expected_on, 1200u + 240u + 16u);
  EXPECT_EQ(frame.CountOn(), expected_on);
}

TEST(WorldRender, PuckIsRoundedToTheNearestPixel) {
  World world = MakeResetWorld();
  p2p::BitFrame frame;
  struct Case {
    double x, y;
    int col, row;
  };
  const Case cases[] = {{100.4, 50.6, 100, 51}, {100.5, 50.5, 101, 51}, {99.49, 3.2, 99, 3}};
  for (const Case& k : cases) {
    world.mutable_state().puck_x = k.x;
    world.mutable_state().puck_y = k.y;
    world.Render(frame);
    EXPECT_EQ(CountMismatches(world.config(), world.state(), frame), 0);
    for (int dy = -1; dy <= 4; ++dy) {
      for (int dx = -1; dx <= 4; ++dx) {
        const bool inside = dx >= 0 && dx < 4 && dy >= 0 && dy < 4;
        EXPECT_EQ(frame.Get(k.col + dx, k.row + dy), inside)
            << "puck at (" << k.x << ", " << k.y << "), offset (" << dx << ", " << dy << ")";
      }
    }
  }
}

// A 43 x 41 world (rows that do not align with bytes) with a fast puck and short episodes, whose
// objects' old and new places often overlap.
WorldConfig Narrow() {
  WorldConfig narrow;
  narrow.width = 43;
  narrow.height = 41;
  narrow.paddle_height = 7;
  narrow.paddle_margin = 0;
  narrow.paddle_width = 3;
  narrow.puck_size = 3;
  narrow.puck_speed_x = 2.5;
  narrow.puck_vy_max = 1.5;
  narrow.max_steps = 60;
  return narrow;
}

TEST(WorldRender, EveryFrameOfRandomPlayIsExactlyTheStatesPixels) {
  // Render redraws only what moved since the last frame: over random play, episode ends,
  // clipped pucks, a puck teleported onto and behind the paddles (old and new places
  // overlapping) and worlds copied mid-episode, every frame must still be the state's pixels.
  const WorldConfig narrow = Narrow();
  WorldConfig fast;
  fast.puck_speed_x = 7.0;  // over a paddle width a step
  fast.english = 1.0;
  fast.random_x_direction = true;
  fast.max_steps = 300;
  for (const WorldConfig& c : {WorldConfig{}, narrow, fast}) {
    World world = MakeResetWorld(c, 3);
    p2p::Rng rng(5);
    for (int i = 0; i < 3000; ++i) {
      if (world.episode_over()) {
        world.Reset();
      } else {
        world.Step(static_cast<Action>(rng.UniformInt(kNumActions)));
      }
      if (rng.Bernoulli(0.02)) {
        // Onto a paddle (or partly behind it), or off the frame's edges.
        world.mutable_state().puck_x = rng.Uniform(-c.puck_size, c.width);
        world.mutable_state().puck_y =
            world.state().paddle_y + rng.Uniform(-c.puck_size, c.paddle_height);
      }
      const p2p::BitFrame& frame = world.Render();
      ASSERT_EQ(CountMismatches(c, world.state(), frame), 0)
          << "width " << c.width << " step " << i;
      if (i % 500 == 250) {
        // A copy carries its frame along and renders on from it.
        World copy = world;
        if (!copy.episode_over()) copy.Step(Action::kUp);
        ASSERT_EQ(CountMismatches(c, copy.state(), copy.Render()), 0) << "copy at step " << i;
      }
    }
  }
}

TEST(WorldRender, RedrawnRowsHoldEveryRowThatChanged) {
  // What a frame encoder is told it need not compare: over random play and episode ends, in
  // narrow worlds whose objects overlap (the frame drawn whole), and with noise.
  const WorldConfig narrow = Narrow();
  WorldConfig noisy;
  noisy.pixel_noise = 0.001;
  for (const WorldConfig& c : {WorldConfig{}, narrow, noisy}) {
    World world = MakeResetWorld(c, 3);
    ASSERT_NO_FATAL_FAILURE(test_support::ExpectRedrawnRowsHoldTheChanges(world, 1500, 5))
        << "width " << c.width << ", noise " << c.pixel_noise;
  }
  // The first frame is drawn whole.
  World world = MakeResetWorld();
  EXPECT_EQ(world.RedrawnRows().count, 0u) << "nothing rendered yet";
  world.Render();
  const World::RowRanges first = world.RedrawnRows();
  ASSERT_EQ(first.count, 1u);
  EXPECT_EQ(first.ranges[0].first, 0);
  EXPECT_EQ(first.ranges[0].last, world.config().height);
  EXPECT_EQ(world.frames_rendered(), 1u);
}

TEST(WorldRender, PuckPartlyOffTheFrameIsClipped) {
  World world = MakeResetWorld();
  p2p::BitFrame frame;
  for (double x : {-3.0, -2.0, -1.0, 297.0, 298.0, 299.0}) {
    world.mutable_state().puck_x = x;
    world.mutable_state().puck_y = 40;
    world.Render(frame);
    const int visible = x < 0 ? 4 + static_cast<int>(x) : 300 - static_cast<int>(x);
    EXPECT_EQ(frame.CountOn(), 1200u + 240u + 4u * static_cast<size_t>(visible)) << "x " << x;
    EXPECT_EQ(CountMismatches(world.config(), world.state(), frame), 0) << "x " << x;
  }
}

TEST(WorldRender, BackgroundIsExactlyTheWalls) {
  World world = MakeResetWorld();
  p2p::BitFrame frame(17, 3);  // wrong size on purpose: it must be resized
  world.RenderBackground(frame);
  ASSERT_EQ(frame.width(), 300);
  ASSERT_EQ(frame.height(), 200);
  EXPECT_EQ(frame.CountOn(), 1200u);
  for (int y = 0; y < 200; ++y) {
    for (int x = 0; x < 300; x += 7) ASSERT_EQ(frame.Get(x, y), y <= 1 || y >= 198);
  }
}

TEST(WorldRender, RenderReusesAFrameWithStaleContents) {
  World world = MakeResetWorld();
  p2p::BitFrame frame(300, 200);
  for (auto& b : frame.mutable_bytes()) b = 0xa5;
  const uint8_t* buffer = frame.bytes().data();
  world.Render(frame);
  EXPECT_EQ(frame.bytes().data(), buffer);  // no reallocation
  EXPECT_EQ(CountMismatches(world.config(), world.state(), frame), 0);
}

TEST(WorldRender, NoiseOffGivesNoStrayPixelsOverManyEpisodes) {
  World world = MakeWorld({}, 11);
  p2p::Rng actions(99);
  p2p::BitFrame frame;
  for (int i = 0; i < 3000; ++i) {
    if (!world.started() || world.episode_over()) {
      world.Reset();
    } else {
      world.Step(static_cast<Action>(actions.UniformInt(kNumActions)));
    }
    world.Render(frame);
    ASSERT_EQ(CountMismatches(world.config(), world.state(), frame), 0) << "frame " << i;
  }
}

// ---------------------------------------------------------------------------------------------
// Noise.

// Flipped pixels of noisy frames against the noiseless reference, over `frames` frames.
struct NoiseCounts {
  std::vector<int> per_frame;
  std::vector<long> per_bin;  // flips by pixel-index decile
  long on_walls = 0;          // flips of wall pixels (on -> off)
};

NoiseCounts CountNoise(double p, int frames, uint64_t seed) {
  WorldConfig c;
  c.pixel_noise = p;
  c.max_steps = frames + 1;
  World world = MakeResetWorld(c, seed);
  world.mutable_state().puck_vx = 0;  // one long episode
  NoiseCounts counts;
  counts.per_bin.assign(10, 0);
  p2p::BitFrame frame;
  const long pixels = static_cast<long>(c.width) * c.height;
  for (int f = 0; f < frames; ++f) {
    world.Step(Action::kSteady);
    world.Render(frame);
    int flips = 0;
    for (int y = 0; y < c.height; ++y) {
      for (int x = 0; x < c.width; ++x) {
        if (frame.Get(x, y) == ExpectedPixel(c, world.state(), x, y)) continue;
        ++flips;
        counts.per_bin[static_cast<size_t>((static_cast<long>(y) * c.width + x) * 10 / pixels)]++;
        counts.on_walls += y < c.wall_thickness || y >= c.height - c.wall_thickness;
      }
    }
    counts.per_frame.push_back(flips);
  }
  return counts;
}

TEST(WorldNoise, OneInAThousandFlipsAboutSixtyPixelsPerFrame) {
  constexpr int kFrames = 1000;
  const NoiseCounts counts = CountNoise(0.001, kFrames, 5);
  long total = 0;
  for (int flips : counts.per_frame) {
    // Binomial(60000, 0.001): mean 60, sd 7.7; [20, 110] is beyond 5 sd on both sides.
    EXPECT_GE(flips, 20);
    EXPECT_LE(flips, 110);
    total += flips;
  }
  // Mean over 1000 frames: sd 0.245, so [58.5, 61.5] is a 6-sd bound.
  const double mean = static_cast<double>(total) / kFrames;
  EXPECT_GT(mean, 58.5);
  EXPECT_LT(mean, 61.5);
  // Spread over the whole frame: each decile expects 6000 flips (sd 77).
  for (long bin : counts.per_bin) {
    EXPECT_GT(bin, 5500);
    EXPECT_LT(bin, 6500);
  }
  // On-pixels flip too: 1200 wall pixels x 0.001 x 1000 frames = 1200 expected (sd 35).
  EXPECT_GT(counts.on_walls, 1000);
  EXPECT_LT(counts.on_walls, 1400);
}

TEST(WorldNoise, NoiseIsRedrawnForEveryFrame) {
  WorldConfig c;
  c.pixel_noise = 0.001;
  World world = MakeResetWorld(c);
  p2p::BitFrame first;
  p2p::BitFrame second;
  world.Render(first);
  world.Render(second);  // same state, fresh noise
  EXPECT_NE(first, second);
  EXPECT_GT(CountMismatches(c, world.state(), first), 20);
  EXPECT_GT(CountMismatches(c, world.state(), second), 20);
}

TEST(WorldNoise, FlipRateMatchesTheConfiguredProbability) {
  // Covers both sides of the skip table: tiny p (most draws skip whole tables) and large p.
  struct Case {
    double p;
    int frames;
  };
  for (const Case k : {Case{1e-5, 2000}, Case{0.05, 40}, Case{0.5, 10}}) {
    const NoiseCounts counts = CountNoise(k.p, k.frames, 3);
    long total = 0;
    for (int flips : counts.per_frame) total += flips;
    const double n = 60000.0 * k.frames;
    const double expected = n * k.p;
    const double sd = std::sqrt(n * k.p * (1 - k.p));
    EXPECT_NEAR(static_cast<double>(total), expected, 6 * sd) << "p = " << k.p;
  }
}

TEST(WorldNoise, NoiseDoesNotChangeTheDynamics) {
  WorldConfig noisy;
  noisy.pixel_noise = 0.001;
  World clean_world = MakeWorld({}, 21);
  World noisy_world = MakeWorld(noisy, 21);
  p2p::Rng actions(4);
  p2p::BitFrame clean_frame;
  p2p::BitFrame noisy_frame;
  long flips = 0;
  for (int i = 0; i < 3000; ++i) {
    if (!clean_world.started() || clean_world.episode_over()) {
      ASSERT_TRUE(!noisy_world.started() || noisy_world.episode_over());
      clean_world.Reset();
      noisy_world.Reset();
    } else {
      const auto action = static_cast<Action>(actions.UniformInt(kNumActions));
      const StepOutcome a = clean_world.Step(action);
      const StepOutcome b = noisy_world.Step(action);
      ASSERT_EQ(a.reward, b.reward);
      ASSERT_EQ(a.terminated, b.terminated);
      ASSERT_EQ(a.truncated, b.truncated);
    }
    clean_world.Render(clean_frame);
    noisy_world.Render(noisy_frame);
    WorldState noisy_state = noisy_world.state();
    noisy_state.noise_rng = clean_world.state().noise_rng;  // the only field allowed to differ
    ASSERT_EQ(noisy_state, clean_world.state()) << "frame " << i;
    for (size_t b = 0; b < clean_frame.bytes().size(); ++b) {
      flips += __builtin_popcount(clean_frame.bytes()[b] ^ noisy_frame.bytes()[b]);
    }
  }
  EXPECT_GT(flips, 3000 * 50);
  EXPECT_LT(flips, 3000 * 70);
}

// ---------------------------------------------------------------------------------------------
// Determinism.

// Plays `frames` frames with random actions from `action_seed`, resetting when an episode ends;
// returns every frame and the rewards.
std::pair<std::vector<p2p::BitFrame>, std::vector<double>> Play(World& world, int frames,
                                                                uint64_t action_seed) {
  std::vector<p2p::BitFrame> seen;
  std::vector<double> rewards;
  p2p::Rng actions(action_seed);
  p2p::BitFrame frame;
  for (int i = 0; i < frames; ++i) {
    if (!world.started() || world.episode_over()) {
      world.Reset();
    } else {
      rewards.push_back(world.Step(static_cast<Action>(actions.UniformInt(kNumActions))).reward);
    }
    world.Render(frame);
    seen.push_back(frame);
  }
  return {seen, rewards};
}

TEST(WorldDeterminism, SameSeedAndActionsGiveIdenticalFrames) {
  WorldConfig c;
  c.pixel_noise = 0.001;
  World a = MakeWorld(c, 1234);
  World b = MakeWorld(c, 1234);
  const auto [frames_a, rewards_a] = Play(a, 1500, 8);
  const auto [frames_b, rewards_b] = Play(b, 1500, 8);
  EXPECT_EQ(frames_a, frames_b);
  EXPECT_EQ(rewards_a, rewards_b);
  EXPECT_EQ(a.state(), b.state());
}

TEST(WorldDeterminism, DifferentSeedGivesDifferentPlay) {
  World a = MakeWorld({}, 1);
  World b = MakeWorld({}, 2);
  a.Reset();
  b.Reset();
  EXPECT_NE(a.state().puck_vy, b.state().puck_vy);
  World a2 = MakeWorld({}, 1);
  World b2 = MakeWorld({}, 2);
  const auto [frames_a, rewards_a] = Play(a2, 500, 8);
  const auto [frames_b, rewards_b] = Play(b2, 500, 8);
  EXPECT_EQ(frames_a.front(), frames_b.front());  // the reset frame does not show vy yet
  EXPECT_NE(frames_a, frames_b);
}

TEST(WorldDeterminism, ResetWithSeedRestartsTheStreams) {
  World a = MakeWorld({}, 1);
  World b = MakeWorld({}, 99);
  a.Reset();
  a.Reset();
  b.Reset(1);  // the same streams as a freshly created world with seed 1
  World fresh = MakeWorld({}, 1);
  fresh.Reset();
  EXPECT_EQ(b.state().puck_vy, fresh.state().puck_vy);
  EXPECT_EQ(b.state().dynamics_rng, fresh.state().dynamics_rng);
  EXPECT_NE(a.state().puck_vy, fresh.state().puck_vy);  // a drew its second value
}

TEST(WorldDeterminism, CopiedWorldContinuesIdentically) {
  WorldConfig c;
  c.pixel_noise = 0.01;
  World original = MakeWorld(c, 5);
  Play(original, 100, 3);
  World copy = original;  // cloning is a plain copy
  const auto [frames_a, rewards_a] = Play(original, 400, 6);
  const auto [frames_b, rewards_b] = Play(copy, 400, 6);
  EXPECT_EQ(frames_a, frames_b);
  EXPECT_EQ(rewards_a, rewards_b);
}

// ---------------------------------------------------------------------------------------------
// Options: english, other sizes and speeds.

TEST(WorldOptions, EnglishChangesVyWithTheHitOffset) {
  WorldConfig c;
  c.english = 1.0;
  struct Case {
    int puck_row_from_paddle_top;
    double expected_vy;
  };
  // Paddle centre at +15; puck centre at row + 2; offset = (row + 2 - 15) / 15.
  const Case cases[] = {{13, 0.0}, {20, 7.0 / 15.0}, {2, -11.0 / 15.0}, {-3, -1.0}};
  for (const Case& k : cases) {
    for (bool right : {true, false}) {
      World world = MakeResetWorld(c);
      right ? AimAtRightPaddle(world) : AimAtLeftPaddle(world);
      world.mutable_state().puck_y = world.state().paddle_y + k.puck_row_from_paddle_top;
      ASSERT_EQ(world.Step(Action::kSteady).reward, 1.0);
      EXPECT_NEAR(world.state().puck_vy, k.expected_vy, 1e-12)
          << "row offset " << k.puck_row_from_paddle_top;
    }
  }
  // Without english the same off-centre hit leaves vy alone.
  World plain = MakeResetWorld();
  AimAtRightPaddle(plain, 0.3);
  plain.mutable_state().puck_y = plain.state().paddle_y + 20;
  ASSERT_EQ(plain.Step(Action::kSteady).reward, 1.0);
  EXPECT_EQ(plain.state().puck_vy, 0.3);
}

TEST(WorldOptions, CentreBandHitReflectsButScoresOnlyOffCentre) {
  WorldConfig c;
  c.centre_band = 0.5;
  struct Case {
    int puck_row_from_paddle_top;
    double expected_reward;
  };
  // Paddle centre at +15; puck centre at row + 2; offset = (row + 2 - 15) / 15; it scores
  // when |offset| >= 0.5, i.e. the centres 7.5 px apart or more.
  const Case cases[] = {{13, 0.0}, {18, 0.0}, {8, 0.0}, {21, 1.0}, {5, 1.0}, {-3, 1.0}};
  for (const Case& k : cases) {
    for (bool right : {true, false}) {
      World world = MakeResetWorld(c);
      right ? AimAtRightPaddle(world, 0.2) : AimAtLeftPaddle(world, 0.2);
      world.mutable_state().puck_y = world.state().paddle_y + k.puck_row_from_paddle_top;
      const double vx = world.state().puck_vx;
      const StepOutcome out = world.Step(Action::kSteady);
      EXPECT_EQ(out.reward, k.expected_reward) << "row offset " << k.puck_row_from_paddle_top;
      EXPECT_EQ(world.state().puck_vx, -vx) << "a hit in the band still reflects the puck";
      EXPECT_EQ(world.state().puck_vy, 0.2) << "vy is english's alone";
      EXPECT_EQ(world.state().hits, k.expected_reward > 0 ? 1 : 0);
      EXPECT_FALSE(out.terminated);
    }
  }
}

TEST(WorldOptions, EnglishKeepsVyWithinPuckSpeed) {
  WorldConfig c;
  c.english = 2.0;
  World world = MakeResetWorld(c);
  AimAtRightPaddle(world, 2.5);
  world.mutable_state().puck_y = world.state().paddle_y + 25;  // near the bottom end
  ASSERT_EQ(world.Step(Action::kSteady).reward, 1.0);
  EXPECT_EQ(world.state().puck_vy, 3.0);
}

TEST(WorldOptions, LargerWorldBehaves) {
  WorldConfig c;
  c.width = 400;
  c.height = 240;
  c.wall_thickness = 3;
  c.paddle_height = 40;
  c.puck_size = 6;
  c.paddle_speed = 4;
  c.puck_speed_x = 4.0;
  World world = MakeResetWorld(c, 17);
  const WorldState& s = world.state();
  EXPECT_EQ(s.puck_x, 197.0);
  EXPECT_EQ(s.puck_y, 117.0);
  EXPECT_EQ(s.puck_vx, 4.0);
  EXPECT_EQ(s.paddle_y, 100);
  EXPECT_EQ(c.right_paddle_x(), 386);
  p2p::BitFrame frame;
  world.Render(frame);
  EXPECT_EQ(frame.width(), 400);
  EXPECT_EQ(frame.height(), 240);
  EXPECT_EQ(frame.CountOn(), 6u * 400u + 2u * 4u * 40u + 36u);
  EXPECT_EQ(CountMismatches(c, s, frame), 0);

  // A right hit at the new face (386 - 6 = 380): 379 + 4 = 383 -> 377.
  AimAtRightPaddle(world);
  ASSERT_EQ(world.Step(Action::kSteady).reward, 1.0);
  EXPECT_EQ(world.state().puck_vx, -4.0);
  EXPECT_DOUBLE_EQ(world.state().puck_x, 377.0);

  // Paddles stop at the thicker walls, moving 4 px per step.
  world.mutable_state().puck_vx = 0;
  for (int i = 0; i < 40; ++i) world.Step(Action::kDown);
  EXPECT_EQ(world.state().paddle_y, 240 - 3 - 40);
  for (int i = 0; i < 60; ++i) world.Step(Action::kUp);
  EXPECT_EQ(world.state().paddle_y, 3);
  world.Render(frame);
  EXPECT_EQ(CountMismatches(c, world.state(), frame), 0);

  // A tracking policy plays the full episode; random play ends in a miss.
  World tracked = MakeResetWorld(c, 18);
  while (!tracked.episode_over()) tracked.Step(Track(tracked));
  EXPECT_TRUE(tracked.state().truncated);
  EXPECT_GT(tracked.state().hits, 5);
  World idle = MakeResetWorld(c, 19);
  idle.mutable_state().puck_y = 10;
  const std::vector<StepOutcome> outcomes = RunUntilOver(idle, Action::kSteady);
  EXPECT_EQ(outcomes.back().reward, -1.0);
  EXPECT_TRUE(outcomes.back().terminated);
}

TEST(WorldOptions, SmallestWorldRendersAndPlays) {
  WorldConfig c;
  c.width = 40;
  c.height = 40;
  c.wall_thickness = 1;
  c.paddle_width = 1;
  c.paddle_height = 8;
  c.paddle_margin = 0;
  c.puck_size = 1;
  c.puck_speed_x = 1.0;
  World world = MakeWorld(c, 2);
  p2p::BitFrame frame;
  for (int i = 0; i < 500; ++i) {
    if (!world.started() || world.episode_over()) {
      world.Reset();
    } else {
      world.Step(Track(world));
    }
    world.Render(frame);
    ASSERT_EQ(CountMismatches(c, world.state(), frame), 0) << "frame " << i;
  }
  EXPECT_GT(world.state().hits + (world.state().episode - 1), 0);
}

// ---------------------------------------------------------------------------------------------
// Config validation.

TEST(WorldConfigValidation, DefaultsAreTheDocumentedOnes) {
  const WorldConfig c;
  EXPECT_TRUE(c.Validate().ok());
  EXPECT_EQ(c.width, 300);
  EXPECT_EQ(c.height, 200);
  EXPECT_EQ(c.wall_thickness, 2);
  EXPECT_EQ(c.paddle_width, 4);
  EXPECT_EQ(c.paddle_height, 30);
  EXPECT_EQ(c.left_paddle_x(), 10);
  EXPECT_EQ(c.right_paddle_x(), 286);
  EXPECT_EQ(c.paddle_speed, 2);
  EXPECT_EQ(c.puck_size, 4);
  EXPECT_EQ(c.puck_speed_x, 3.0);
  EXPECT_EQ(c.puck_vy_max, 0.5);
  EXPECT_FALSE(c.random_x_direction);
  EXPECT_EQ(c.english, 0.0);
  EXPECT_EQ(c.pixel_noise, 0.0);
  EXPECT_EQ(c.max_steps, 1000);
}

TEST(WorldConfigValidation, ErrorsNameTheField) {
  struct Case {
    const char* field;
    void (*corrupt)(WorldConfig&);
  };
  const Case cases[] = {
      {"width", [](WorldConfig& c) { c.width = 39; }},
      {"width", [](WorldConfig& c) { c.width = 5000; }},
      {"height", [](WorldConfig& c) { c.height = 0; }},
      {"wall_thickness", [](WorldConfig& c) { c.wall_thickness = 0; }},
      {"wall_thickness", [](WorldConfig& c) { c.wall_thickness = 51; }},
      {"paddle_width", [](WorldConfig& c) { c.paddle_width = 0; }},
      {"paddle_height", [](WorldConfig& c) { c.paddle_height = 197; }},
      {"paddle_margin", [](WorldConfig& c) { c.paddle_margin = -1; }},
      {"paddle_speed", [](WorldConfig& c) { c.paddle_speed = 0; }},
      {"puck_size", [](WorldConfig& c) { c.puck_size = 31; }},
      {"puck_speed_x", [](WorldConfig& c) { c.puck_speed_x = 0.0; }},
      {"puck_speed_x", [](WorldConfig& c) { c.puck_speed_x = 13.0; }},
      {"puck_speed_x", [](WorldConfig& c) { c.puck_speed_x = std::nan(""); }},
      {"puck_vy_max", [](WorldConfig& c) { c.puck_vy_max = -0.1; }},
      {"puck_vy_max", [](WorldConfig& c) { c.puck_vy_max = 3.5; }},
      {"english", [](WorldConfig& c) { c.english = 2.5; }},
      {"centre_band", [](WorldConfig& c) { c.centre_band = 1.5; }},
      {"centre_band", [](WorldConfig& c) { c.centre_band = -0.1; }},
      {"centre_band", [](WorldConfig& c) { c.centre_band = std::nan(""); }},
      {"pixel_noise", [](WorldConfig& c) { c.pixel_noise = 0.6; }},
      {"pixel_noise", [](WorldConfig& c) { c.pixel_noise = -1e-9; }},
      {"max_steps", [](WorldConfig& c) { c.max_steps = 0; }},
      // Geometry: margins so wide the paddles leave no room for the puck.
      {"paddle_margin",
       [](WorldConfig& c) {
         c.width = 100;
         c.paddle_margin = 25;
         c.puck_size = 12;
       }},
  };
  for (const Case& k : cases) {
    WorldConfig c;
    k.corrupt(c);
    const p2p::Status status = c.Validate();
    EXPECT_EQ(status.code(), p2p::StatusCode::kInvalidArgument) << k.field;
    EXPECT_NE(status.message().find(k.field), std::string::npos)
        << "expected '" << k.field << "' in: " << status.message();
    auto world = World::Create(c, 1);
    ASSERT_FALSE(world.ok()) << k.field;
    EXPECT_EQ(world.status().message(), status.message());
  }
}

// Every integer field at the extremes of int, alone and with the others at their defaults:
// the validation itself must not overflow (height - 2 * wall_thickness and the like), and the
// error names the field.
TEST(WorldConfigValidation, ExtremeIntegersAreRefusedNamingTheField) {
  struct Field {
    const char* name;
    int WorldConfig::*member;
  };
  const Field fields[] = {
      {"width", &WorldConfig::width},
      {"height", &WorldConfig::height},
      {"wall_thickness", &WorldConfig::wall_thickness},
      {"paddle_width", &WorldConfig::paddle_width},
      {"paddle_height", &WorldConfig::paddle_height},
      {"paddle_margin", &WorldConfig::paddle_margin},
      {"paddle_speed", &WorldConfig::paddle_speed},
      {"puck_size", &WorldConfig::puck_size},
      {"max_steps", &WorldConfig::max_steps},
  };
  for (const Field& f : fields) {
    for (const int value : {std::numeric_limits<int>::max(), std::numeric_limits<int>::min(), -1,
                            std::numeric_limits<int>::max() / 2 + 1}) {
      WorldConfig c;
      c.*f.member = value;
      const p2p::Status status = c.Validate();
      EXPECT_EQ(status.code(), p2p::StatusCode::kInvalidArgument) << f.name << " = " << value;
      EXPECT_NE(status.message().find(f.name), std::string::npos)
          << "expected '" << f.name << "' in: " << status.message();
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The golden hash.
//
// It pins the world's behaviour: a fixed world seed and a fixed action script give 2,000
// frames whose bytes, rewards and ends hash to the committed constants. ANY change of these
// values is a change of the world's behaviour (physics, rendering, RNG use or noise) and breaks
// reproducibility against earlier runs: make it on purpose, say so in the commit message.
// To regenerate: build and run `world_test --gtest_filter='WorldGolden.*'`; the failure message
// prints the new value.
//
// Hash: 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3), fed for each
// frame in order: the 7,500 packed frame bytes (bit order of pong/common/bit_frame.h); then, for
// frames that follow a step, one byte of reward + 1 (0, 1 or 2), one byte terminated, one byte
// truncated. A frame follows a reset (episode start) or a step. Action script: an Rng seeded
// with DeriveSeed(kGoldenSeed, "golden/actions") picks an action with UniformInt(3) and holds
// it for 1 + UniformInt(20) steps (sticky, so the paddles sweep and hit now and then).

constexpr uint64_t kGoldenSeed = 20081;  // ICDL 2008, run 1
constexpr int kGoldenFrames = 2000;

class Fnv1a64 {
 public:
  void Add(uint8_t byte) {
    hash_ ^= byte;
    hash_ *= 0x100000001b3ULL;
  }
  void Add(std::span<const uint8_t> bytes) {
    for (uint8_t b : bytes) Add(b);
  }
  uint64_t value() const { return hash_; }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ULL;
};

struct GoldenRun {
  uint64_t hash = 0;
  int episodes = 0;
  int hits = 0;
  int misses = 0;
  int wall_bounces = 0;
};

GoldenRun RunGolden(const WorldConfig& config) {
  World world = MakeWorld(config, kGoldenSeed);
  p2p::Rng script(p2p::DeriveSeed(kGoldenSeed, "golden/actions"));
  Fnv1a64 hash;
  GoldenRun run;
  p2p::BitFrame frame;
  Action action = Action::kSteady;
  uint64_t hold = 0;
  for (int f = 0; f < kGoldenFrames; ++f) {
    if (!world.started() || world.episode_over()) {
      world.Reset();
      ++run.episodes;
      world.Render(frame);
      hash.Add(frame.bytes());
      continue;
    }
    if (hold == 0) {
      action = static_cast<Action>(script.UniformInt(kNumActions));
      hold = 1 + script.UniformInt(20);
    }
    --hold;
    const double vy = world.state().puck_vy;
    const StepOutcome out = world.Step(action);
    run.hits += out.reward > 0;
    run.misses += out.terminated;
    run.wall_bounces += out.reward <= 0 && (world.state().puck_vy > 0) != (vy > 0);
    world.Render(frame);
    hash.Add(frame.bytes());
    hash.Add(static_cast<uint8_t>(out.reward + 1));
    hash.Add(static_cast<uint8_t>(out.terminated));
    hash.Add(static_cast<uint8_t>(out.truncated));
  }
  run.hash = hash.value();
  return run;
}

std::string Describe(const GoldenRun& run) {
  std::ostringstream out;
  out << "golden hash is now 0x" << std::hex << run.hash << std::dec << " (" << run.episodes
      << " episodes, " << run.hits << " hits, " << run.misses << " misses, " << run.wall_bounces
      << " wall bounces)";
  return out.str();
}

TEST(WorldGolden, DefaultWorldHash) {
  constexpr uint64_t kExpected = 0x14e82295729676e0ULL;
  const GoldenRun run = RunGolden(WorldConfig{});
  // The script must exercise the physics for the hash to pin it. (At vy < 0.5 the puck needs
  // about four hits in a row to reach a wall, which random play does not do: the options
  // world below pins the wall bounces.)
  EXPECT_GT(run.episodes, 5);
  EXPECT_GT(run.hits, 0);
  EXPECT_GT(run.misses, 5);
  EXPECT_EQ(run.hash, kExpected) << Describe(run);
}

TEST(WorldGolden, OptionsWorldHash) {
  // The optional paths: noise, english, random x direction, another size, steeper pucks.
  WorldConfig c;
  c.width = 320;
  c.height = 240;
  c.puck_vy_max = 3.0;
  c.pixel_noise = 0.001;
  c.english = 0.5;
  c.random_x_direction = true;
  constexpr uint64_t kExpected = 0xc3d85309552dcd08ULL;
  const GoldenRun run = RunGolden(c);
  EXPECT_GT(run.episodes, 5);
  EXPECT_GT(run.hits, 0);
  EXPECT_GT(run.wall_bounces, 0);
  EXPECT_EQ(run.hash, kExpected) << Describe(run);
}

TEST(WorldGolden, CentreBandWorldHash) {
  // Hits inside the paddles' centre band reflect the puck and score 0.
  WorldConfig c;
  c.centre_band = 0.5;
  c.puck_vy_max = 1.5;
  constexpr uint64_t kExpected = 0x587729c6da5d1c60ULL;
  const GoldenRun run = RunGolden(c);
  EXPECT_GT(run.episodes, 5);
  EXPECT_GT(run.hits, 0);
  EXPECT_EQ(run.hash, kExpected) << Describe(run);
}

}  // namespace
}  // namespace pong::world
