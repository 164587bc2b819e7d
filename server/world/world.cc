#include "server/world/world.h"

#include <algorithm>
#include <cmath>

namespace pong::world {
namespace {

// Rounds a non-negative-or-negative pixel coordinate to the nearest pixel, halves upwards.
int RoundPx(double v) { return static_cast<int>(std::floor(v + 0.5)); }

void FillRect(p2p::BitFrame& frame, int x, int y, int w, int h) {
  for (int row = y; row < y + h; ++row) frame.SetRowSpan(row, x, x + w - 1);
}

}  // namespace

World::World(const WorldConfig& config, uint64_t seed) : config_(config) {
  state_.dynamics_rng = p2p::Rng(p2p::DeriveSeed(seed, "world/dynamics"));
  state_.noise_rng = p2p::Rng(p2p::DeriveSeed(seed, "world/noise"));
}

p2p::Result<World> World::Create(const WorldConfig& config, uint64_t seed) {
  if (auto status = config.Validate(); !status.ok()) return status;
  return World(config, seed);
}

void World::Reset(uint64_t seed) {
  state_.dynamics_rng = p2p::Rng(p2p::DeriveSeed(seed, "world/dynamics"));
  state_.noise_rng = p2p::Rng(p2p::DeriveSeed(seed, "world/noise"));
  Reset();
}

void World::Reset() {
  const WorldConfig& c = config_;
  state_.paddle_y = (c.height - c.paddle_height) / 2;
  state_.puck_x = (c.width - c.puck_size) / 2.0;
  state_.puck_y = (c.height - c.puck_size) / 2.0;
  state_.puck_vx = c.puck_speed_x;
  if (c.random_x_direction && state_.dynamics_rng.Bernoulli(0.5)) state_.puck_vx = -c.puck_speed_x;
  // Uniform on the open interval (-vmax, +vmax): redraw the one excluded end point.
  double vy = -c.puck_vy_max;
  while (c.puck_vy_max > 0 && vy == -c.puck_vy_max) {
    vy = state_.dynamics_rng.Uniform(-c.puck_vy_max, c.puck_vy_max);
  }
  state_.puck_vy = c.puck_vy_max > 0 ? vy : 0.0;
  state_.step = 0;
  state_.hits = 0;
  state_.terminated = false;
  state_.truncated = false;
  ++state_.episode;
}

StepOutcome World::Step(Action action) {
  P2P_CHECK_MSG(started() && !episode_over(), "World::Step needs an episode in progress");
  const WorldConfig& c = config_;
  WorldState& s = state_;
  StepOutcome out;

  // Paddles first, so the puck meets the paddles where the agent just moved them.
  if (action == Action::kUp) s.paddle_y -= c.paddle_speed;
  if (action == Action::kDown) s.paddle_y += c.paddle_speed;
  s.paddle_y = std::clamp(s.paddle_y, c.field_top(), c.field_bottom() - c.paddle_height);

  const double prev_x = s.puck_x;
  s.puck_x += s.puck_vx;
  s.puck_y += s.puck_vy;

  // Walls reflect the puck about the wall surface.
  const double top = c.field_top();
  const double bottom = c.field_bottom() - c.puck_size;
  if (s.puck_y < top) {
    s.puck_y = std::min(2 * top - s.puck_y, bottom);
    s.puck_vy = -s.puck_vy;
  } else if (s.puck_y > bottom) {
    s.puck_y = std::max(2 * bottom - s.puck_y, top);
    s.puck_vy = -s.puck_vy;
  }

  // A paddle hit: the puck crossed a paddle face this step while their rows overlap.
  const int puck_row = RoundPx(s.puck_y);
  const bool rows_overlap =
      puck_row < s.paddle_y + c.paddle_height && puck_row + c.puck_size > s.paddle_y;
  const double left_face = c.left_paddle_x() + c.paddle_width;
  const double right_face = c.right_paddle_x() - c.puck_size;  // puck_x at contact
  bool hit = false;
  if (rows_overlap && s.puck_vx < 0 && prev_x >= left_face && s.puck_x < left_face) {
    s.puck_x = 2 * left_face - s.puck_x;
    hit = true;
  } else if (rows_overlap && s.puck_vx > 0 && prev_x <= right_face && s.puck_x > right_face) {
    s.puck_x = 2 * right_face - s.puck_x;
    hit = true;
  }
  if (hit) {
    s.puck_vx = -s.puck_vx;
    const double half = c.paddle_height / 2.0;
    const double offset = (s.puck_y + c.puck_size / 2.0 - (s.paddle_y + half)) / half;
    s.puck_vy += c.english * std::clamp(offset, -1.0, 1.0);
    ++s.hits;
    out.reward = 1.0;
  }

  // The puck has left once it is wholly off either end of the frame.
  if (s.puck_x + c.puck_size <= 0 || s.puck_x >= c.width) {
    s.terminated = true;
    out.reward = -1.0;
  }
  ++s.step;
  if (!s.terminated && s.step >= c.max_steps) s.truncated = true;
  out.terminated = s.terminated;
  out.truncated = s.truncated;
  return out;
}

void World::RenderBackground(p2p::BitFrame& frame) const {
  const WorldConfig& c = config_;
  if (frame.width() != c.width || frame.height() != c.height) {
    frame = p2p::BitFrame(c.width, c.height);
  } else {
    frame.Clear();
  }
  FillRect(frame, 0, 0, c.width, c.wall_thickness);
  FillRect(frame, 0, c.field_bottom(), c.width, c.wall_thickness);
}

void World::DrawObjects(p2p::BitFrame& frame) const {
  const WorldConfig& c = config_;
  FillRect(frame, c.left_paddle_x(), state_.paddle_y, c.paddle_width, c.paddle_height);
  FillRect(frame, c.right_paddle_x(), state_.paddle_y, c.paddle_width, c.paddle_height);
  FillRect(frame, RoundPx(state_.puck_x), RoundPx(state_.puck_y), c.puck_size, c.puck_size);
}

void World::ApplyNoise(p2p::BitFrame& frame) {
  // Two pixels per 64-bit draw, each compared with a 32-bit threshold: exact integer
  // arithmetic, so the noise is the same on every machine.
  const auto threshold = static_cast<uint64_t>(std::ldexp(config_.pixel_noise, 32));
  const size_t n = frame.pixel_count();
  for (size_t i = 0; i < n; i += 2) {
    const uint64_t r = state_.noise_rng.Next();
    if ((r & 0xffffffffULL) < threshold) frame.Flip(i);
    if (i + 1 < n && (r >> 32) < threshold) frame.Flip(i + 1);
  }
}

void World::Render(p2p::BitFrame& frame) {
  RenderBackground(frame);
  DrawObjects(frame);
  if (config_.pixel_noise > 0) ApplyNoise(frame);
}

}  // namespace pong::world
