#include "server/world/world_config.h"

#include <fmt/format.h>

namespace pong::world {
namespace {

// Integer fields are compared in 64 bits: the bounds are computed from other fields (e.g.
// height - 2 * wall_thickness) before those fields are known to be in range, and no value of an
// int field can overflow that arithmetic in int64_t.
p2p::Status CheckRange(const char* field, int64_t value, int64_t lo, int64_t hi) {
  if (value >= lo && value <= hi) return p2p::Status::Ok();
  return p2p::InvalidArgument(fmt::format(
      "world config field '{}' = {} is out of range; allowed [{}, {}]", field, value, lo, hi));
}

p2p::Status CheckRange(const char* field, double value, double lo, double hi) {
  if (value >= lo && value <= hi) return p2p::Status::Ok();
  return p2p::InvalidArgument(fmt::format(
      "world config field '{}' = {} is out of range; allowed [{}, {}]", field, value, lo, hi));
}

}  // namespace

p2p::Status WorldConfig::Validate() const {
  const int64_t w = width;
  const int64_t h = height;
  const p2p::Status checks[] = {
      CheckRange("width", w, 40, 4096),
      CheckRange("height", h, 40, 4096),
      CheckRange("wall_thickness", wall_thickness, 1, h / 4),
      CheckRange("paddle_width", paddle_width, 1, w / 8),
      CheckRange("paddle_height", paddle_height, 1, h - 2 * int64_t{wall_thickness}),
      CheckRange("paddle_margin", paddle_margin, 0, w / 4),
      CheckRange("paddle_speed", paddle_speed, 1, h),
      CheckRange("puck_size", int64_t{puck_size}, 1, paddle_height),
      CheckRange("puck_speed_x", puck_speed_x, 1e-3, 3.0 * puck_size),
      CheckRange("puck_vy_max", puck_vy_max, 0.0, puck_speed_x),
      CheckRange("english", english, 0.0, 2.0),
      CheckRange("pixel_noise", pixel_noise, 0.0, 0.5),
      CheckRange("max_steps", int64_t{max_steps}, 1, 1'000'000),
  };
  for (const auto& s : checks) {
    if (!s.ok()) return s;
  }
  if (puck_size > height - 2 * wall_thickness) {
    return p2p::InvalidArgument(
        fmt::format("world config: puck_size {} does not fit between the walls (height {} - 2 x "
                    "wall_thickness {}); use a smaller puck or a taller frame",
                    puck_size, height, wall_thickness));
  }
  if (right_paddle_x() - (left_paddle_x() + paddle_width) < 4 * puck_size) {
    return p2p::InvalidArgument(
        fmt::format("world config: paddles leave no room for the puck (width {}, paddle_margin {}, "
                    "paddle_width {}, puck_size {}); use a wider frame or smaller margins",
                    width, paddle_margin, paddle_width, puck_size));
  }
  return ValidateChanges();
}

p2p::Status WorldConfig::ValidateChanges() const {
  bool seen[3] = {false, false, false};
  for (size_t i = 0; i < changes.size(); ++i) {
    const ScheduledChange& ch = changes[i];
    const auto kind = static_cast<size_t>(ch.kind);
    if (kind >= 3) {
      return p2p::InvalidArgument(fmt::format("world config: changes[{}] has no kind", i));
    }
    if (seen[kind]) {
      return p2p::InvalidArgument(fmt::format(
          "world config: changes[{}] repeats a kind; schedule at most one second puck, one "
          "obstacle and one paddle height change",
          i));
    }
    seen[kind] = true;
    if (ch.episode < 1) {
      return p2p::InvalidArgument(fmt::format(
          "world config: changes[{}].episode = {} is out of range; allowed >= 1 (1 is the "
          "first episode)",
          i, ch.episode));
    }
    if (ch.kind == ChangeKind::kPaddleHeight &&
        (ch.paddle_height < puck_size || ch.paddle_height > height - 2 * wall_thickness)) {
      return p2p::InvalidArgument(fmt::format(
          "world config: changes[{}].paddle_height = {} is out of range; allowed [{}, {}] "
          "(puck_size to the field's height)",
          i, ch.paddle_height, puck_size, height - 2 * wall_thickness));
    }
    if (ch.kind == ChangeKind::kObstacle) {
      const int x_lo = left_paddle_x() + paddle_width + puck_size;
      const int x_hi = right_paddle_x() - puck_size;
      const bool inside = ch.width >= 1 && ch.height >= 1 && ch.x >= x_lo &&
                          ch.x + ch.width <= x_hi && ch.y >= field_top() &&
                          ch.y + ch.height <= field_bottom();
      if (!inside) {
        return p2p::InvalidArgument(fmt::format(
            "world config: changes[{}] obstacle at ({}, {}) of {} x {} must lie in columns "
            "[{}, {}) and rows [{}, {}) (inside the field, clear of the paddles by puck_size)",
            i, ch.x, ch.y, ch.width, ch.height, x_lo, x_hi, field_top(), field_bottom()));
      }
      const int px = (width - puck_size) / 2;
      const int py = (height - puck_size) / 2;
      if (ch.x < px + puck_size + 1 && ch.x + ch.width + 1 > px && ch.y < py + puck_size + 1 &&
          ch.y + ch.height + 1 > py) {
        return p2p::InvalidArgument(fmt::format(
            "world config: changes[{}] obstacle at ({}, {}) of {} x {} covers the puck's start "
            "(columns {}-{}, rows {}-{}); move it away from the centre",
            i, ch.x, ch.y, ch.width, ch.height, px, px + puck_size - 1, py, py + puck_size - 1));
      }
    }
  }
  return p2p::Status::Ok();
}

}  // namespace pong::world
