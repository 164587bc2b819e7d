#pragma once

// WorldOverrides: the changes a trial or an experiment makes to the server's default world
// (docs/world.md, "Configuration"), as a plain struct; each field unset keeps the server's
// default, and the server checks the ranges when the world is created. It becomes the wire's
// pong.v1.WorldConfig only where a world is created (ToProto), so the experiment's config
// does not depend on the protocol's message types.

#include <cstdint>
#include <optional>

#include "pong/v1/pong.pb.h"

namespace bootstrap::runtime {

struct WorldOverrides {
  std::optional<uint32_t> width;           // px
  std::optional<uint32_t> height;          // px
  std::optional<uint32_t> wall_thickness;  // rows
  std::optional<uint32_t> paddle_width;    // px
  std::optional<uint32_t> paddle_height;   // px
  std::optional<uint32_t> paddle_margin;   // px from each end to its paddle
  std::optional<uint32_t> paddle_speed;    // px per step
  std::optional<uint32_t> puck_size;       // px
  std::optional<double> puck_speed_x;      // px per step
  std::optional<double> puck_vy_max;       // the initial vy is uniform in (-v, +v)
  std::optional<bool> random_x_direction;  // the puck starts leftwards or rightwards
  std::optional<double> english;           // vy change per unit hit offset
  std::optional<double> pixel_noise;       // per-pixel flip probability
  std::optional<uint32_t> max_steps;       // truncation step
  std::optional<double> centre_band;       // a hit scores only off this central band

  // Sets every field `other` sets to its value there.
  void MergeFrom(const WorldOverrides& other);
  // Whether no field is set (the default world).
  bool empty() const;

  friend bool operator==(const WorldOverrides&, const WorldOverrides&) = default;
};

// Calls f(name, member) for each field, in the order above: `name` is the field's name in
// pong.v1.WorldConfig (and in the experiment's manifest), `member` a pointer to the member.
template <class F>
void ForEachWorldOverride(F&& f) {
  f("width", &WorldOverrides::width);
  f("height", &WorldOverrides::height);
  f("wall_thickness", &WorldOverrides::wall_thickness);
  f("paddle_width", &WorldOverrides::paddle_width);
  f("paddle_height", &WorldOverrides::paddle_height);
  f("paddle_margin", &WorldOverrides::paddle_margin);
  f("paddle_speed", &WorldOverrides::paddle_speed);
  f("puck_size", &WorldOverrides::puck_size);
  f("puck_speed_x", &WorldOverrides::puck_speed_x);
  f("puck_vy_max", &WorldOverrides::puck_vy_max);
  f("random_x_direction", &WorldOverrides::random_x_direction);
  f("english", &WorldOverrides::english);
  f("pixel_noise", &WorldOverrides::pixel_noise);
  f("max_steps", &WorldOverrides::max_steps);
  f("centre_band", &WorldOverrides::centre_band);
}

// The wire form, for CreateWorld: the set fields set, the others unset.
pong::v1::WorldConfig ToProto(const WorldOverrides& overrides);

}  // namespace bootstrap::runtime
