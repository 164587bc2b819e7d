#pragma once

// The Pong world (docs/world.md): pure simulation, no I/O, no transport.
//
// A World pairs an immutable WorldConfig with a copyable WorldState (positions, velocities,
// counters and both RNG streams); cloning a world is a plain copy. The same config, seed and
// action sequence give the same frames, rewards and ends, bit for bit.
//
// Coordinates: x grows rightwards from column 0, y grows downwards from row 0. Positions are
// the real-valued top-left corners of the objects; a pixel is on where the puck, rounded to the
// nearest pixel, covers it. Not thread-safe; one World per thread.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pong/common/action.h"
#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "pong/common/status.h"
#include "server/world/world_config.h"

namespace pong::world {

// The three-valued motor signal (pong/common/action.h). Both paddles move together. Up
// decreases y.
using p2p::Action;
using p2p::kNumActions;

// Everything that changes as the world runs. Plain value: copy it to clone the world.
struct WorldState {
  double puck_x = 0;      // top-left column of the puck, px (real-valued)
  double puck_y = 0;      // top-left row of the puck, px (real-valued)
  double puck_vx = 0;     // px per step
  double puck_vy = 0;     // px per step
  int paddle_y = 0;       // top row of both paddles (they move together)
  int paddle_height = 0;  // rows of both paddles: the config's, or a scheduled change's
  // A second puck (a scheduled kSecondPuck change): its top-left corner and velocity.
  bool second_puck = false;
  double puck2_x = 0;
  double puck2_y = 0;
  double puck2_vx = 0;
  double puck2_vy = 0;
  bool obstacle = false;    // a scheduled kObstacle change holds: the block is in the field
  int step = 0;             // steps taken in the current episode
  int episode = 0;          // episodes started since creation (the first is 1 after Reset)
  int hits = 0;             // scoring paddle hits in the current episode (+1 each)
  bool terminated = false;  // the puck left the field
  bool truncated = false;   // the episode reached max_steps
  p2p::Rng dynamics_rng;    // draws the initial puck velocity
  p2p::Rng noise_rng;       // draws pixel noise (a separate stream: noise never alters play)

  friend bool operator==(const WorldState&, const WorldState&) = default;
};

// One object as the world has it (ground truth): its rectangle and velocity.
struct ObjectTruth {
  const char* name;  // "left_paddle", "right_paddle", "puck", "puck2", "obstacle"
  double x;          // top-left corner, px (the pucks' real-valued)
  double y;
  int width;
  int height;
  double vx;  // px/step
  double vy;
};

// What one step produced.
struct StepOutcome {
  double reward = 0;  // +1 per paddle hit, -1 when the puck leaves, else 0
  bool terminated = false;
  bool truncated = false;
};

class World {
 public:
  // Validates `config` and builds a world whose RNG streams derive from `seed`. The world
  // starts un-reset: call Reset() before Step().
  static p2p::Result<World> Create(const WorldConfig& config, uint64_t seed);

  // Starts a new episode: applies the scheduled changes due by this episode, then paddles
  // centred, puck centred with vx = +puck_speed_x (or a random sign if random_x_direction) and
  // vy uniform in (-puck_vy_max, +puck_vy_max); a second puck, when scheduled, centred with
  // the opposite vx and its own vy drawn next.
  void Reset();
  // Reseeds both RNG streams from `seed`, then Reset().
  void Reset(uint64_t seed);

  // Advances one step. Requires an episode in progress (Reset() called and the episode not yet
  // terminated or truncated); stepping a finished episode is a bug of the caller (CHECK).
  // Order within a step: the paddles move (and stop at the walls), the puck moves, bounces
  // off a wall (vy = -vy, reflected about the wall surface), then off a paddle face it
  // crossed this step while their rendered rows overlap (vx = -vx, reflected about the face,
  // reward +1). The episode terminates (reward -1) once no pixel of the rounded puck is in
  // the frame, and is truncated (not terminated) when `step` reaches max_steps.
  StepOutcome Step(Action action);

  // Draws the current frame into the world's own frame and returns it (valid until the next
  // Render or until the world is destroyed), including pixel noise when configured. Noise
  // comes from its own RNG stream (see WorldState::noise_rng), so it never changes the
  // dynamics; each pixel flips independently with probability pixel_noise. Without noise only
  // the rows an object left or entered since the last Render are redrawn (the rest of the
  // frame is already right), unless objects' old and new places overlap, when the whole frame
  // is drawn again; the frame is the same either way. No heap allocation after the first call.
  const p2p::BitFrame& Render();
  // Rows [first, last) of a frame.
  struct RowRange {
    int first = 0;
    int last = 0;
  };
  // Row ranges in increasing order and apart (neither overlapping nor touching).
  struct RowRanges {
    std::array<RowRange, 20> ranges{};  // 4 a moved object at most
    size_t count = 0;
    std::span<const RowRange> rows() const { return {ranges.data(), count}; }
  };
  // The frames Render has drawn since the world was made (0 before the first): the number of
  // the frame the last Render returned.
  uint64_t frames_rendered() const { return frames_rendered_; }
  // The rows outside which the last Render's frame equals the one Render drew before it: the
  // rows an object left or entered; every row when the frame was drawn whole (the first one, a
  // noisy one, or objects' old and new places overlapping). Worked out when asked, so a Render
  // costs nothing more for it.
  RowRanges RedrawnRows() const;
  // The same frame, copied into `frame` (resized if needed; its allocation is reused once it
  // has the world's size).
  void Render(p2p::BitFrame& frame);
  // Every object present (paddles, pucks, obstacle), for ground truth.
  std::vector<ObjectTruth> Objects() const;

  // Draws the noiseless scenery only (the walls, and the obstacle once it is in the field):
  // the true static background, for tests.
  // Same allocation behaviour as Render().
  void RenderBackground(p2p::BitFrame& frame) const;

  bool episode_over() const { return state_.terminated || state_.truncated; }
  bool started() const { return state_.episode > 0; }

  const WorldConfig& config() const { return config_; }
  const WorldState& state() const { return state_; }
  // Ground-truth access for tests and server tools: overwrite the state (e.g. to set up a hit).
  WorldState& mutable_state() { return state_; }

 private:
  World(const WorldConfig& config, uint64_t seed);
  // The pixels an object covers: columns [x0, x1), rows [y0, y1), clipped to the frame
  // (empty when x0 >= x1 or y0 >= y1).
  struct PixelRect {
    int x0 = 0;
    int x1 = 0;
    int y0 = 0;
    int y1 = 0;
    friend bool operator==(const PixelRect&, const PixelRect&) = default;
  };
  static constexpr int kObjects = 5;  // left paddle, right paddle, puck, puck 2, obstacle
  using ObjectRects = std::array<PixelRect, kObjects>;

  ObjectRects CurrentRects() const;
  // The obstacle change (nullptr without one).
  const ScheduledChange* ObstacleChange() const;
  void ApplyNoise(p2p::BitFrame& frame);

  WorldConfig config_;
  WorldState state_;
  // Derived from config_ once, at construction (never part of the state):
  // the walls, copied into every rendered frame;
  p2p::BitFrame background_;
  // noise_survival_[k] = (1 - pixel_noise)^(k + 1) in units of 2^-64 (empty without noise):
  // the chance that the next k + 1 pixels all stay unflipped, for geometric skipping.
  std::vector<uint64_t> noise_survival_;
  // What the last Render drew (empty before the first): the frame and where its objects are.
  p2p::BitFrame frame_;
  ObjectRects drawn_{};
  // For RedrawnRows: where the objects were drawn before the last Render, and whether it drew
  // the frame whole.
  ObjectRects drawn_before_{};
  bool drawn_whole_ = true;
  uint64_t frames_rendered_ = 0;
};

}  // namespace pong::world
