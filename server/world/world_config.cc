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
  return p2p::Status::Ok();
}

}  // namespace pong::world
