#include "server/codec.h"

#include <fmt/format.h>

#include <limits>

namespace pong::server {
namespace {

p2p::Status CopyInt(const char* field, bool has, uint32_t value, int& out) {
  if (!has) return p2p::Status::Ok();
  if (value > static_cast<uint32_t>(std::numeric_limits<int>::max())) {
    return p2p::InvalidArgument(
        fmt::format("world config field '{}' = {} is too large", field, value));
  }
  out = static_cast<int>(value);
  return p2p::Status::Ok();
}

}  // namespace

p2p::Result<world::WorldConfig> ConfigFromProto(const pong::v1::WorldConfig& o) {
  world::WorldConfig c;
  const p2p::Status ints[] = {
      CopyInt("width", o.has_width(), o.width(), c.width),
      CopyInt("height", o.has_height(), o.height(), c.height),
      CopyInt("wall_thickness", o.has_wall_thickness(), o.wall_thickness(), c.wall_thickness),
      CopyInt("paddle_width", o.has_paddle_width(), o.paddle_width(), c.paddle_width),
      CopyInt("paddle_height", o.has_paddle_height(), o.paddle_height(), c.paddle_height),
      CopyInt("paddle_margin", o.has_paddle_margin(), o.paddle_margin(), c.paddle_margin),
      CopyInt("paddle_speed", o.has_paddle_speed(), o.paddle_speed(), c.paddle_speed),
      CopyInt("puck_size", o.has_puck_size(), o.puck_size(), c.puck_size),
      CopyInt("max_steps", o.has_max_steps(), o.max_steps(), c.max_steps),
  };
  for (const auto& s : ints) {
    if (!s.ok()) return s;
  }
  if (o.has_puck_speed_x()) c.puck_speed_x = o.puck_speed_x();
  if (o.has_puck_vy_max()) c.puck_vy_max = o.puck_vy_max();
  if (o.has_random_x_direction()) c.random_x_direction = o.random_x_direction();
  if (o.has_english()) c.english = o.english();
  if (o.has_pixel_noise()) c.pixel_noise = o.pixel_noise();
  return c;
}

pong::v1::WorldConfig ConfigToProto(const world::WorldConfig& c) {
  pong::v1::WorldConfig o;
  o.set_width(static_cast<uint32_t>(c.width));
  o.set_height(static_cast<uint32_t>(c.height));
  o.set_wall_thickness(static_cast<uint32_t>(c.wall_thickness));
  o.set_paddle_width(static_cast<uint32_t>(c.paddle_width));
  o.set_paddle_height(static_cast<uint32_t>(c.paddle_height));
  o.set_paddle_margin(static_cast<uint32_t>(c.paddle_margin));
  o.set_paddle_speed(static_cast<uint32_t>(c.paddle_speed));
  o.set_puck_size(static_cast<uint32_t>(c.puck_size));
  o.set_puck_speed_x(c.puck_speed_x);
  o.set_puck_vy_max(c.puck_vy_max);
  o.set_random_x_direction(c.random_x_direction);
  o.set_english(c.english);
  o.set_pixel_noise(c.pixel_noise);
  o.set_max_steps(static_cast<uint32_t>(c.max_steps));
  return o;
}

p2p::Result<world::Action> ActionFromProto(int wire_action) {
  switch (wire_action) {
    case pong::v1::ACTION_UP:
      return world::Action::kUp;
    case pong::v1::ACTION_DOWN:
      return world::Action::kDown;
    case pong::v1::ACTION_STEADY:
      return world::Action::kSteady;
    default:
      return p2p::InvalidArgument(fmt::format(
          "action {} is out of range; use ACTION_UP (1), ACTION_DOWN (2) or ACTION_STEADY (3)",
          wire_action));
  }
}

pong::v1::Action ActionToProto(world::Action action) {
  return static_cast<pong::v1::Action>(static_cast<int>(action) + 1);
}

void EncodeFrame(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding,
                 pong::v1::Frame& wire) {
  wire.set_width(static_cast<uint32_t>(frame.width()));
  wire.set_height(static_cast<uint32_t>(frame.height()));
  wire.set_encoding(encoding);
  std::string* data = wire.mutable_data();
  const auto bytes = frame.bytes();
  if (encoding == pong::v1::FRAME_ENCODING_BYTES) {
    data->resize(frame.pixel_count());
    for (size_t i = 0; i < frame.pixel_count(); ++i) {
      (*data)[i] = static_cast<char>((bytes[i >> 3] >> (7 - (i & 7))) & 1);
    }
  } else {
    data->assign(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  }
}

}  // namespace pong::server
