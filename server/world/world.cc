#include "server/world/world.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <span>
#include <utility>

namespace pong::world {
namespace {

// Pixels skipped per lookup of the noise table. Larger tables need fewer RNG draws at small
// noise levels (at p = 0.001 about 1.6 draws per flipped pixel) but cost memory per world.
// A power of two, for the branch-free search in ApplyNoise.
constexpr size_t kNoiseTableSize = 1024;
static_assert(std::has_single_bit(kNoiseTableSize));

// Rounds a pixel coordinate to the nearest pixel, halves upwards.
int RoundPx(double v) { return static_cast<int>(std::floor(v + 0.5)); }

// Sets the bits first..last (inclusive, first <= last) of an MSB-first packed bit buffer.
void SetBits(uint8_t* bytes, size_t first, size_t last) {
  const size_t b0 = first >> 3;
  const size_t b1 = last >> 3;
  const auto head = static_cast<uint8_t>(0xffu >> (first & 7));
  const auto tail = static_cast<uint8_t>(0xffu << (7 - (last & 7)));
  if (b0 == b1) {
    bytes[b0] |= static_cast<uint8_t>(head & tail);
    return;
  }
  bytes[b0] |= head;
  // Objects are a few pixels wide: skip the call for spans of at most two bytes.
  if (b1 - b0 > 1) std::memset(bytes + b0 + 1, 0xff, b1 - b0 - 1);
  bytes[b1] |= tail;
}

// Copies the bits first..last (inclusive, first <= last) of an MSB-first packed bit buffer
// from `from`, leaving the other bits of their bytes as they are.
void CopyBits(uint8_t* bytes, const uint8_t* from, size_t first, size_t last) {
  const size_t b0 = first >> 3;
  const size_t b1 = last >> 3;
  const auto head = static_cast<uint8_t>(0xffu >> (first & 7));
  const auto tail = static_cast<uint8_t>(0xffu << (7 - (last & 7)));
  const auto blend = [&](size_t b, uint8_t mask) {
    bytes[b] = static_cast<uint8_t>((bytes[b] & ~mask) | (from[b] & mask));
  };
  if (b0 == b1) {
    blend(b0, static_cast<uint8_t>(head & tail));
    return;
  }
  blend(b0, head);
  if (b1 - b0 > 1) std::memcpy(bytes + b0 + 1, from + b0 + 1, b1 - b0 - 1);
  blend(b1, tail);
}

bool Empty(int lo, int hi) { return lo >= hi; }

// Turns on the pixels of columns [x0, x1) in rows [y0, y1) (already clipped to the frame).
void SetRows(p2p::BitFrame& frame, int x0, int x1, int y0, int y1) {
  if (Empty(x0, x1)) return;
  uint8_t* bytes = frame.mutable_bytes().data();
  const auto width = static_cast<size_t>(frame.width());
  for (int row = y0; row < y1; ++row) {
    const size_t start = static_cast<size_t>(row) * width;
    SetBits(bytes, start + static_cast<size_t>(x0), start + static_cast<size_t>(x1 - 1));
  }
}

// Puts the pixels of columns [x0, x1) in rows [y0, y1) back to `background`'s.
void RestoreRows(p2p::BitFrame& frame, const p2p::BitFrame& background, int x0, int x1, int y0,
                 int y1) {
  if (Empty(x0, x1)) return;
  uint8_t* bytes = frame.mutable_bytes().data();
  const uint8_t* from = background.bytes().data();
  const auto width = static_cast<size_t>(frame.width());
  for (int row = y0; row < y1; ++row) {
    const size_t start = static_cast<size_t>(row) * width;
    CopyBits(bytes, from, start + static_cast<size_t>(x0), start + static_cast<size_t>(x1 - 1));
  }
}

// Calls part(x0, x1, y0, y1) for each part of `from` (a PixelRect) that redrawing an object
// moved from `from` to `to` touches: with its columns unchanged, the rows of `from` outside
// `to` (with the rectangles given the other way round, the rows it entered); else the whole of
// `from`. A part may be empty.
template <typename Rect, typename Part>
void ForEachRedrawnPart(const Rect& from, const Rect& to, Part part) {
  if (from.x0 != to.x0 || from.x1 != to.x1) {
    part(from.x0, from.x1, from.y0, from.y1);
    return;
  }
  part(from.x0, from.x1, from.y0, std::min(from.y1, to.y0));
  part(from.x0, from.x1, std::max(from.y0, to.y1), from.y1);
}

// Turns on the w x h rectangle with top-left pixel (x, y), clipped to the frame.
void FillRect(p2p::BitFrame& frame, int x, int y, int w, int h) {
  SetRows(frame, std::max(x, 0), std::min(x + w, frame.width()), std::max(y, 0),
          std::min(y + h, frame.height()));
}

// The geometric-skip table for flip probability p > 0: entry k is (1 - p)^(k + 1) scaled to
// 2^64. Built with IEEE multiplications only (no libm), so it is the same on every machine.
std::vector<uint64_t> NoiseSurvivalTable(double p) {
  std::vector<uint64_t> table(kNoiseTableSize);
  double survive = 1.0;
  for (auto& entry : table) {
    survive *= 1.0 - p;
    const double scaled = std::ldexp(survive, 64);
    entry = scaled >= 0x1p64 ? UINT64_MAX : static_cast<uint64_t>(scaled);
  }
  return table;
}

// One puck's move within a step, after the paddles moved (World::Step has the order): moves
// it, reflects it off the walls, off the obstacle (if any) and off a paddle face it crossed.
// Returns whether it hit a paddle in a way that scores: every hit when centre_band is 0,
// otherwise only a hit whose offset from the paddle's centre is at least centre_band (a hit
// inside the band reflects the puck all the same).
struct PuckMotion {
  double& x;
  double& y;
  double& vx;
  double& vy;
};

bool MovePuck(const WorldConfig& c, const WorldState& s, const ScheduledChange* obstacle,
              PuckMotion p) {
  const double prev_x = p.x;
  p.x += p.vx;
  p.y += p.vy;

  // Walls reflect the puck about the wall surface.
  const double top = c.field_top();
  const double bottom = c.field_bottom() - c.puck_size;
  if (p.y < top) {
    p.y = std::min(2 * top - p.y, bottom);
    p.vy = -p.vy;
  } else if (p.y > bottom) {
    p.y = std::max(2 * bottom - p.y, top);
    p.vy = -p.vy;
  }

  // The obstacle reflects the puck about the face it crossed: a vertical face when the puck
  // was clear of the block's columns before this step, else a horizontal one.
  if (obstacle != nullptr) {
    const double size = c.puck_size;
    const double x0 = obstacle->x;
    const double x1 = obstacle->x + obstacle->width;
    const double y0 = obstacle->y;
    const double y1 = obstacle->y + obstacle->height;
    if (p.x < x1 && p.x + size > x0 && p.y < y1 && p.y + size > y0) {
      if (prev_x + size <= x0 || prev_x >= x1) {
        p.x = p.vx > 0 ? 2 * (x0 - size) - p.x : 2 * x1 - p.x;
        p.vx = -p.vx;
      } else {
        p.y = p.vy > 0 ? 2 * (y0 - size) - p.y : 2 * y1 - p.y;
        p.y = std::clamp(p.y, top, bottom);
        p.vy = -p.vy;
      }
    }
  }

  // A paddle hit: the puck crossed a paddle face this step while their rows overlap (in
  // rendered pixels, so a hit is what the frame shows).
  const int puck_row = RoundPx(p.y);
  const bool rows_overlap =
      puck_row < s.paddle_y + s.paddle_height && puck_row + c.puck_size > s.paddle_y;
  const double left_face = c.left_paddle_x() + c.paddle_width;
  const double right_face = c.right_paddle_x() - c.puck_size;  // puck_x at contact
  bool hit = false;
  if (rows_overlap && p.vx < 0 && prev_x >= left_face && p.x < left_face) {
    p.x = 2 * left_face - p.x;
    hit = true;
  } else if (rows_overlap && p.vx > 0 && prev_x <= right_face && p.x > right_face) {
    p.x = 2 * right_face - p.x;
    hit = true;
  }
  if (!hit) return false;
  p.vx = -p.vx;
  const double half = s.paddle_height / 2.0;
  const double offset =
      std::clamp((p.y + c.puck_size / 2.0 - (s.paddle_y + half)) / half, -1.0, 1.0);
  if (c.english > 0) {
    p.vy = std::clamp(p.vy + c.english * offset, -c.puck_speed_x, c.puck_speed_x);
  }
  return c.centre_band == 0 || std::abs(offset) >= c.centre_band;
}

// Whether no pixel of the puck at column x is in the frame any more.
bool PuckLeft(const WorldConfig& c, double x) {
  const int col = RoundPx(x);
  return col + c.puck_size <= 0 || col >= c.width;
}

// Uniform on the open interval (-vmax, +vmax): redraws the excluded end points.
double DrawVy(p2p::Rng& rng, double vmax) {
  double vy = 0.0;
  if (vmax > 0) {
    do {
      vy = rng.Uniform(-vmax, vmax);
    } while (vy <= -vmax || vy >= vmax);
  }
  return vy;
}

void SeedStreams(WorldState& state, uint64_t seed) {
  state.dynamics_rng = p2p::Rng(p2p::DeriveSeed(seed, "world/dynamics"));
  state.noise_rng = p2p::Rng(p2p::DeriveSeed(seed, "world/noise"));
}

}  // namespace

World::World(const WorldConfig& config, uint64_t seed)
    : config_(config), background_(config.width, config.height) {
  SeedStreams(state_, seed);
  state_.paddle_height = config.paddle_height;
  FillRect(background_, 0, 0, config_.width, config_.wall_thickness);
  FillRect(background_, 0, config_.field_bottom(), config_.width, config_.wall_thickness);
  if (config_.pixel_noise > 0) noise_survival_ = NoiseSurvivalTable(config_.pixel_noise);
}

p2p::Result<World> World::Create(const WorldConfig& config, uint64_t seed) {
  if (auto status = config.Validate(); !status.ok()) return status;
  return World(config, seed);
}

void World::Reset(uint64_t seed) {
  SeedStreams(state_, seed);
  Reset();
}

void World::Reset() {
  const WorldConfig& c = config_;
  // The scheduled changes due by the episode this Reset starts.
  const int episode = state_.episode + 1;
  state_.paddle_height = c.paddle_height;
  state_.second_puck = false;
  state_.obstacle = false;
  for (const ScheduledChange& change : c.changes) {
    if (change.episode > episode) continue;
    switch (change.kind) {
      case ChangeKind::kSecondPuck:
        state_.second_puck = true;
        break;
      case ChangeKind::kObstacle:
        state_.obstacle = true;
        break;
      case ChangeKind::kPaddleHeight:
        state_.paddle_height = change.paddle_height;
        break;
    }
  }
  state_.paddle_y = (c.height - state_.paddle_height) / 2;
  state_.puck_x = (c.width - c.puck_size) / 2.0;
  state_.puck_y = (c.height - c.puck_size) / 2.0;
  state_.puck_vx = c.puck_speed_x;
  if (c.random_x_direction && state_.dynamics_rng.Bernoulli(0.5)) state_.puck_vx = -c.puck_speed_x;
  state_.puck_vy = DrawVy(state_.dynamics_rng, c.puck_vy_max);
  if (state_.second_puck) {
    state_.puck2_x = state_.puck_x;
    state_.puck2_y = state_.puck_y;
    state_.puck2_vx = -state_.puck_vx;
    state_.puck2_vy = DrawVy(state_.dynamics_rng, c.puck_vy_max);
  }
  state_.step = 0;
  state_.hits = 0;
  state_.terminated = false;
  state_.truncated = false;
  state_.episode = episode;
}

StepOutcome World::Step(Action action) {
  P2P_CHECK_MSG(started() && !episode_over(), "World::Step needs an episode in progress");
  const WorldConfig& c = config_;
  WorldState& s = state_;
  StepOutcome out;

  // Paddles first, so the puck meets the paddles where the agent just moved them.
  if (action == Action::kUp) s.paddle_y -= c.paddle_speed;
  if (action == Action::kDown) s.paddle_y += c.paddle_speed;
  s.paddle_y = std::clamp(s.paddle_y, c.field_top(), c.field_bottom() - s.paddle_height);

  const ScheduledChange* obstacle = ObstacleChange();
  int hits = MovePuck(c, s, obstacle, {s.puck_x, s.puck_y, s.puck_vx, s.puck_vy}) ? 1 : 0;
  bool left = PuckLeft(c, s.puck_x);
  if (s.second_puck) {
    hits += MovePuck(c, s, obstacle, {s.puck2_x, s.puck2_y, s.puck2_vx, s.puck2_vy}) ? 1 : 0;
    left = left || PuckLeft(c, s.puck2_x);
  }
  s.hits += hits;
  out.reward = hits;
  // The episode ends once a puck has left.
  if (left) {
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
  // Copy-assignment reuses the frame's buffer when the sizes already match.
  frame = background_;
  if (const ScheduledChange* o = ObstacleChange()) FillRect(frame, o->x, o->y, o->width, o->height);
}

const ScheduledChange* World::ObstacleChange() const {
  if (!state_.obstacle) return nullptr;
  for (const ScheduledChange& change : config_.changes) {
    if (change.kind == ChangeKind::kObstacle) return &change;
  }
  return nullptr;
}

std::vector<ObjectTruth> World::Objects() const {
  const WorldConfig& c = config_;
  const WorldState& s = state_;
  std::vector<ObjectTruth> objects = {
      {"left_paddle", static_cast<double>(c.left_paddle_x()), static_cast<double>(s.paddle_y),
       c.paddle_width, s.paddle_height, 0, 0},
      {"right_paddle", static_cast<double>(c.right_paddle_x()), static_cast<double>(s.paddle_y),
       c.paddle_width, s.paddle_height, 0, 0},
      {"puck", s.puck_x, s.puck_y, c.puck_size, c.puck_size, s.puck_vx, s.puck_vy},
  };
  if (s.second_puck) {
    objects.push_back(
        {"puck2", s.puck2_x, s.puck2_y, c.puck_size, c.puck_size, s.puck2_vx, s.puck2_vy});
  }
  if (const ScheduledChange* o = ObstacleChange()) {
    objects.push_back({"obstacle", static_cast<double>(o->x), static_cast<double>(o->y), o->width,
                       o->height, 0, 0});
  }
  return objects;
}

World::ObjectRects World::CurrentRects() const {
  const WorldConfig& c = config_;
  const auto clip = [&](int x, int y, int w, int h) {
    PixelRect r{std::max(x, 0), std::min(x + w, c.width), std::max(y, 0),
                std::min(y + h, c.height)};
    // One canonical empty rectangle, so that two empty ones compare equal.
    return Empty(r.x0, r.x1) || Empty(r.y0, r.y1) ? PixelRect{} : r;
  };
  const WorldState& s = state_;
  ObjectRects rects = {clip(c.left_paddle_x(), s.paddle_y, c.paddle_width, s.paddle_height),
                       clip(c.right_paddle_x(), s.paddle_y, c.paddle_width, s.paddle_height),
                       clip(RoundPx(s.puck_x), RoundPx(s.puck_y), c.puck_size, c.puck_size),
                       PixelRect{}, PixelRect{}};
  if (s.second_puck) {
    rects[3] = clip(RoundPx(s.puck2_x), RoundPx(s.puck2_y), c.puck_size, c.puck_size);
  }
  if (const ScheduledChange* o = ObstacleChange()) rects[4] = clip(o->x, o->y, o->width, o->height);
  return rects;
}

void World::ApplyNoise(p2p::BitFrame& frame) {
  // Geometric skipping: one draw picks the gap to the next flipped pixel by looking up a
  // 64-bit uniform in the survival table (exact integer comparisons, so the same noise on
  // every machine). A draw beyond the table skips kNoiseTableSize clean pixels and draws
  // again, which is exact because the geometric distribution is memoryless.
  const size_t n = frame.pixel_count();
  const uint64_t* table = noise_survival_.data();
  size_t pos = 0;
  while (true) {
    const uint64_t r = state_.noise_rng.Next();
    // Branch-free binary search (random r defeats branch prediction) for the gap: the number
    // of leading entries above r, i.e. how many pixels survive before one flips.
    const uint64_t* base = table;
    for (size_t half = kNoiseTableSize / 2; half > 0; half /= 2) {
      base = base[half - 1] > r ? base + half : base;
    }
    const size_t gap = static_cast<size_t>(base - table) + (*base > r ? 1 : 0);
    pos += gap;
    if (pos >= n) break;
    if (gap != kNoiseTableSize) frame.Flip(pos++);
  }
}

const p2p::BitFrame& World::Render() {
  const ObjectRects now = CurrentRects();
  const auto overlap = [](const PixelRect& a, const PixelRect& b) {
    return !Empty(std::max(a.x0, b.x0), std::min(a.x1, b.x1)) &&
           !Empty(std::max(a.y0, b.y0), std::min(a.y1, b.y1));
  };
  // Redrawing object by object is exact unless one object's old pixels are another's new ones
  // (the old ones are put back to the background before the new ones are drawn). Noise
  // flips pixels anywhere, so a noisy frame is drawn whole.
  bool whole = frame_.width() != config_.width || frame_.height() != config_.height ||
               config_.pixel_noise > 0;
  for (int k = 0; k < kObjects && !whole; ++k) {
    for (int j = 0; j < kObjects; ++j) whole = whole || (j != k && overlap(drawn_[k], now[j]));
  }
  if (whole) {
    frame_ = background_;
    for (const PixelRect& r : now) SetRows(frame_, r.x0, r.x1, r.y0, r.y1);
  } else {
    // First every object's left pixels back to the background, then its new ones on: a
    // paddle that moved with its columns unchanged only redraws the rows it left or entered
    // (the rows RedrawnRows lists).
    for (int k = 0; k < kObjects; ++k) {
      if (drawn_[k] == now[k]) continue;
      ForEachRedrawnPart(drawn_[k], now[k], [this](int x0, int x1, int y0, int y1) {
        RestoreRows(frame_, background_, x0, x1, y0, y1);
      });
    }
    for (int k = 0; k < kObjects; ++k) {
      if (drawn_[k] == now[k]) continue;
      ForEachRedrawnPart(now[k], drawn_[k], [this](int x0, int x1, int y0, int y1) {
        SetRows(frame_, x0, x1, y0, y1);
      });
    }
  }
  drawn_before_ = drawn_;
  drawn_ = now;
  drawn_whole_ = whole;
  ++frames_rendered_;
  if (config_.pixel_noise > 0) ApplyNoise(frame_);
  return frame_;
}

void World::Render(p2p::BitFrame& frame) { frame = Render(); }

World::RowRanges World::RedrawnRows() const {
  RowRanges out;
  if (frames_rendered_ == 0) return out;
  if (drawn_whole_) {
    out.ranges[out.count++] = {0, config_.height};
    return out;
  }
  // The rows Render redrew for each object that moved (ForEachRedrawnPart both ways).
  const auto mark = [&out](int x0, int x1, int y0, int y1) {
    if (!Empty(x0, x1) && !Empty(y0, y1)) out.ranges[out.count++] = {y0, y1};
  };
  for (int k = 0; k < kObjects; ++k) {
    if (drawn_before_[k] == drawn_[k]) continue;
    ForEachRedrawnPart(drawn_before_[k], drawn_[k], mark);
    ForEachRedrawnPart(drawn_[k], drawn_before_[k], mark);
  }
  // Sorted by first row (insertion sort: 20 ranges at most), then those that overlap or touch
  // merged.
  const auto ranges = std::span(out.ranges).first(out.count);
  for (size_t i = 1; i < ranges.size(); ++i) {
    for (size_t j = i; j > 0 && ranges[j].first < ranges[j - 1].first; --j) {
      std::swap(ranges[j], ranges[j - 1]);
    }
  }
  size_t merged = 0;
  for (size_t i = 0; i < ranges.size(); ++i) {
    if (merged > 0 && ranges[i].first <= ranges[merged - 1].last) {
      ranges[merged - 1].last = std::max(ranges[merged - 1].last, ranges[i].last);
    } else {
      ranges[merged++] = ranges[i];
    }
  }
  out.count = merged;
  return out;
}

}  // namespace pong::world
