#pragma once

// WorldConfig: the immutable definition of a Pong world (docs/world.md, "Configuration"). Every
// field has its documented default; Validate() is called once, by World::Create, and names the
// first bad field.

#include <cstdint>
#include <string>
#include <vector>

#include "pong/common/status.h"

namespace pong::world {

// What a scheduled change does (docs/world.md, "Scheduled changes").
enum class ChangeKind : uint8_t {
  kSecondPuck,    // a second puck, launched with the first one in the opposite x direction
  kObstacle,      // a static block in the field that the pucks bounce off
  kPaddleHeight,  // both paddles get a new height
};

// A change the world applies to itself at the start of an episode; it holds from then on.
struct ScheduledChange {
  ChangeKind kind = ChangeKind::kSecondPuck;
  // The episode whose start (the Reset that begins it) applies the change, counted like
  // WorldState::episode: 1 is the first episode after creation. Range: >= 1.
  int episode = 1;
  // kObstacle: the block's top-left pixel and size (px): inside the field, clear of the
  // paddles' columns by puck_size, and not over the puck's start.
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  // kPaddleHeight: the new height (px), in the range of WorldConfig::paddle_height and at
  // least puck_size.
  int paddle_height = 0;

  friend bool operator==(const ScheduledChange&, const ScheduledChange&) = default;
};

struct WorldConfig {
  // Frame size in pixels. Range: width 40..4096, height 40..4096.
  int width = 300;
  int height = 200;
  // Thickness of the top and bottom walls in rows. Range: 1..height/4.
  int wall_thickness = 2;

  // Paddle size in pixels and the gap between each frame end and its paddle's outer side.
  // Defaults put the left paddle on columns 10-13 and the right one on columns 286-289.
  int paddle_width = 4;
  int paddle_height = 30;
  int paddle_margin = 10;
  // Paddle speed in pixels per step (both paddles move together). Range: 1..height.
  int paddle_speed = 2;

  // Puck edge length in pixels (the puck is square). Range: 1..paddle_height.
  int puck_size = 4;
  // Puck horizontal speed at every episode start, pixels per step. Range: (0, 3 * puck_size].
  double puck_speed_x = 3.0;
  // The vertical speed at episode start is uniform in (-puck_vy_max, +puck_vy_max), px/step.
  // Range: [0, puck_speed_x].
  double puck_vy_max = 0.5;
  // When true the initial x direction is drawn at random; otherwise the puck starts rightwards.
  bool random_x_direction = false;
  // "English": on a paddle hit, vy += english * offset, where offset in [-1, 1] is the puck
  // centre's distance from the paddle centre over half the paddle height, and vy is then
  // limited to [-puck_speed_x, +puck_speed_x] so repeated hits cannot make the puck
  // arbitrarily steep. 0 = vy unchanged. Range: [0, 2].
  double english = 0.0;
  // The paddles' centre band, in units of the hit offset above: a hit scores (+1) only when
  // |offset| >= centre_band; a hit inside the band reflects the puck as any hit but scores 0
  // (docs/world.md, "The centre band"). 0 = every hit scores. Range: [0, 1].
  double centre_band = 0.0;

  // Each pixel of each rendered frame is flipped with this probability, independently.
  // Range: [0, 0.5]; values below about 1e-16 act as 0 (double precision).
  double pixel_noise = 0.0;

  // An episode is truncated (not terminated) after this many steps. Range: 1..1,000,000.
  int max_steps = 1000;

  // Changes the world applies at given episodes; at most one of each kind. Empty by default:
  // a world without changes is the world of the fields above, bit for bit.
  std::vector<ScheduledChange> changes;

  // Checks ranges and geometry (paddles inside the frame, puck fits between the walls).
  // Returns kInvalidArgument naming the field and its allowed range.
  p2p::Status Validate() const;
  // The part of Validate() that checks `changes`.
  p2p::Status ValidateChanges() const;

  // Derived geometry, valid after Validate().
  int left_paddle_x() const { return paddle_margin; }
  int right_paddle_x() const { return width - paddle_margin - paddle_width; }
  int field_top() const { return wall_thickness; }              // first row below the wall
  int field_bottom() const { return height - wall_thickness; }  // first row of the wall

  friend bool operator==(const WorldConfig&, const WorldConfig&) = default;
};

}  // namespace pong::world
