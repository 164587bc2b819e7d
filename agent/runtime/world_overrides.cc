#include "agent/runtime/world_overrides.h"

namespace bootstrap::runtime {

void WorldOverrides::MergeFrom(const WorldOverrides& other) {
  ForEachWorldOverride([&](const char*, auto member) {
    if (other.*member) this->*member = other.*member;
  });
}

bool WorldOverrides::empty() const { return *this == WorldOverrides{}; }

pong::v1::WorldConfig ToProto(const WorldOverrides& o) {
  pong::v1::WorldConfig c;
  if (o.width) c.set_width(*o.width);
  if (o.height) c.set_height(*o.height);
  if (o.wall_thickness) c.set_wall_thickness(*o.wall_thickness);
  if (o.paddle_width) c.set_paddle_width(*o.paddle_width);
  if (o.paddle_height) c.set_paddle_height(*o.paddle_height);
  if (o.paddle_margin) c.set_paddle_margin(*o.paddle_margin);
  if (o.paddle_speed) c.set_paddle_speed(*o.paddle_speed);
  if (o.puck_size) c.set_puck_size(*o.puck_size);
  if (o.puck_speed_x) c.set_puck_speed_x(*o.puck_speed_x);
  if (o.puck_vy_max) c.set_puck_vy_max(*o.puck_vy_max);
  if (o.random_x_direction) c.set_random_x_direction(*o.random_x_direction);
  if (o.english) c.set_english(*o.english);
  if (o.pixel_noise) c.set_pixel_noise(*o.pixel_noise);
  if (o.max_steps) c.set_max_steps(*o.max_steps);
  if (o.centre_band) c.set_centre_band(*o.centre_band);
  return c;
}

}  // namespace bootstrap::runtime
