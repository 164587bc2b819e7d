#include "server/world/world_config.h"

#include <fmt/format.h>

namespace pong::world {
namespace {

// Integer fields are compared in 64 bits: the bounds are computed from other fields (e.g.
// height - 2 * wall_thickness) before those fields are known to be in range, and no value of an
// int field can overflow that arithmetic in int64_t.
template <typename T>
p2p::Status CheckRange(const char* field, T value, T lo, T hi) {
  if (value >= lo && value <= hi) return p2p::Status::Ok();
  return p2p::InvalidArgument(fmt::format(
      "world config field '{}' = {} is out of range; allowed [{}, {}]", field, value, lo, hi));
}

// A range bounded by other fields: a client that set only one of them (paddle_height = 1) may
// see the error on another one it left at its default (puck_size = 4), so the message states
// the rule with the values of every field in it and says to change any of them. `rule` is
// called on failure only and gives the rule, e.g. "puck_size <= paddle_height (1)".
template <typename T, typename Rule>
p2p::Status CheckRange(const char* field, T value, T lo, T hi, const char* fields, Rule rule) {
  if (value >= lo && value <= hi) return p2p::Status::Ok();
  return p2p::InvalidArgument(
      fmt::format("world config field '{}' = {} is out of range; allowed [{}, {}] by the rule {}; "
                  "change {}",
                  field, value, lo, hi, rule(), fields));
}

}  // namespace

p2p::Status WorldConfig::Validate() const {
  const int64_t w = width;
  const int64_t h = height;
  const int64_t wall = wall_thickness;
  const p2p::Status checks[] = {
      CheckRange<int64_t>("width", w, 40, 4096),
      CheckRange<int64_t>("height", h, 40, 4096),
      CheckRange<int64_t>("wall_thickness", wall, 1, h / 4, "wall_thickness or height",
                          [&] { return fmt::format("wall_thickness <= height / 4 ({} / 4)", h); }),
      CheckRange<int64_t>("paddle_width", paddle_width, 1, w / 8, "paddle_width or width",
                          [&] { return fmt::format("paddle_width <= width / 8 ({} / 8)", w); }),
      CheckRange<int64_t>("paddle_height", paddle_height, 1, h - 2 * wall,
                          "paddle_height, height or wall_thickness",
                          [&] {
                            return fmt::format(
                                "paddle_height <= height - 2 * wall_thickness ({} - 2 * {}): a "
                                "paddle fits between the walls",
                                h, wall);
                          }),
      CheckRange<int64_t>("paddle_margin", paddle_margin, 0, w / 4, "paddle_margin or width",
                          [&] { return fmt::format("paddle_margin <= width / 4 ({} / 4)", w); }),
      CheckRange<int64_t>("paddle_speed", paddle_speed, 1, h, "paddle_speed or height",
                          [&] { return fmt::format("paddle_speed <= height ({})", h); }),
      CheckRange<int64_t>("puck_size", puck_size, 1, paddle_height, "puck_size or paddle_height",
                          [&] {
                            return fmt::format(
                                "puck_size <= paddle_height ({}): a paddle is at least as tall "
                                "as the puck",
                                paddle_height);
                          }),
      CheckRange("puck_speed_x", puck_speed_x, 1e-3, 3.0 * puck_size, "puck_speed_x or puck_size",
                 [&] {
                   return fmt::format(
                       "puck_speed_x <= 3 * puck_size (3 * {}): the puck moves at "
                       "most three times its size a step",
                       puck_size);
                 }),
      CheckRange("puck_vy_max", puck_vy_max, 0.0, puck_speed_x, "puck_vy_max or puck_speed_x",
                 [&] { return fmt::format("puck_vy_max <= puck_speed_x ({})", puck_speed_x); }),
      CheckRange("english", english, 0.0, 2.0),
      CheckRange("centre_band", centre_band, 0.0, 1.0),
      CheckRange("pixel_noise", pixel_noise, 0.0, 0.5),
      CheckRange<int64_t>("max_steps", max_steps, 1, 1'000'000),
  };
  for (const auto& s : checks) {
    if (!s.ok()) return s;
  }
  if (puck_size > height - 2 * wall_thickness) {
    return p2p::InvalidArgument(fmt::format(
        "world config: puck_size {} does not fit between the walls, by the rule puck_size <= "
        "height - 2 * wall_thickness ({} - 2 * {}); change puck_size, height or wall_thickness",
        puck_size, height, wall_thickness));
  }
  if (const int gap = right_paddle_x() - (left_paddle_x() + paddle_width); gap < 4 * puck_size) {
    return p2p::InvalidArgument(fmt::format(
        "world config: the paddles leave no room for the puck, by the rule width - 2 * "
        "paddle_margin - 2 * paddle_width >= 4 * puck_size ({} - 2 * {} - 2 * {} = {} < 4 * {}); "
        "change width, paddle_margin, paddle_width or puck_size",
        width, paddle_margin, paddle_width, gap, puck_size));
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
