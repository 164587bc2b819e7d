// Fuzzes the agent's perception with arbitrary frames: the learning period (background model,
// components against the learned background, trackers, object discovery), the perceiver it
// returns, and the connected-component labeler on its own. Frames are as the client hands
// them over: any bytes of the packed layout, the padding bits of the last byte included.
//
// An input is a header and then the frames:
//   byte 0, 1   width and height, 1 + byte % 128 each (the bound: frames up to 128 x 128, so
//               that an input runs in milliseconds)
//   byte 2      connectivity (bit 0), track_through_contact (bit 1), min_component_area
//               1 + (byte >> 2) % 4
//   byte 3      background_steps 1 + byte % 8
//   byte 4      tracking_steps 1 + byte % 64
//   byte 5      persistence byte % 4, change_confirmation 1 + (byte >> 2) % 8
//   byte 6      an episode boundary (BeginEpisode) every 1 + byte % 32 frames
//   byte 7      min_presence (1 + byte % 20) / 20
//   the rest    frames of PackedSize(width, height) bytes each (at most 64); the learning
//               period and then the perceiver cycle through them, an all-off frame when there
//               are none.
// Besides "never crashes": every component lies inside the frame with a consistent area,
// centroid and perimeter, and the perceiver's values match its variable names.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "agent/perception/components.h"
#include "agent/perception/learning_period.h"
#include "agent/perception/perception_config.h"
#include "pong/common/bit_frame.h"
#include "pong/common/check.h"

namespace {

using bootstrap::perception::Component;
using bootstrap::perception::ComponentLabeler;
using bootstrap::perception::Connectivity;

constexpr size_t kHeaderBytes = 8;
constexpr size_t kMaxFrames = 64;

void CheckComponents(const std::vector<Component>& components, int active_pixels, int width,
                     int height, bool all) {
  int64_t area = 0;
  for (const Component& c : components) {
    P2P_CHECK(c.area >= 1 && c.box.width >= 1 && c.box.height >= 1);
    P2P_CHECK(c.box.left >= 0 && c.box.top >= 0 && c.box.right() < width &&
              c.box.bottom() < height);
    P2P_CHECK(c.area <= c.box.width * c.box.height);
    P2P_CHECK(c.centroid_x >= c.box.left && c.centroid_x <= c.box.right());
    P2P_CHECK(c.centroid_y >= c.box.top && c.centroid_y <= c.box.bottom());
    P2P_CHECK(c.perimeter >= 4 && c.perimeter <= 4 * c.area);
    area += c.area;
  }
  if (all) {
    P2P_CHECK(area == active_pixels);
  } else {
    P2P_CHECK(area <= active_pixels);
  }
  P2P_CHECK(active_pixels >= 0 && static_cast<size_t>(active_pixels) <=
                                      static_cast<size_t>(width) * static_cast<size_t>(height));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < kHeaderBytes) return 0;
  const int width = 1 + data[0] % 128;
  const int height = 1 + data[1] % 128;
  bootstrap::perception::PerceptionConfig config;
  config.connectivity = (data[2] & 1) ? Connectivity::kFour : Connectivity::kEight;
  config.track_through_contact = (data[2] & 2) != 0;
  config.min_component_area = 1 + (data[2] >> 2) % 4;
  config.background_steps = 1 + data[3] % 8;
  config.tracking_steps = 1 + data[4] % 64;
  config.persistence = data[5] % 4;
  config.change_confirmation = 1 + (data[5] >> 2) % 8;
  const int episode_frames = 1 + data[6] % 32;
  config.min_presence = (1 + data[7] % 20) / 20.0;
  config.min_tracker_observations = 1;
  P2P_CHECK(config.Validate().ok());

  const size_t packed = p2p::PackedSize(width, height);
  const std::span<const uint8_t> body(data + kHeaderBytes, size - kHeaderBytes);
  std::vector<p2p::BitFrameView> frames;
  for (size_t at = 0; at + packed <= body.size() && frames.size() < kMaxFrames; at += packed) {
    frames.emplace_back(width, height, body.subspan(at, packed));
  }
  const p2p::BitFrame off(width, height);
  if (frames.empty()) frames.push_back(off.view());

  ComponentLabeler labeler;
  for (const p2p::BitFrameView& frame : frames) {
    for (Connectivity connectivity : {Connectivity::kEight, Connectivity::kFour}) {
      CheckComponents(labeler.Label(frame, connectivity), labeler.active_pixels(), width, height,
                      true);
      CheckComponents(labeler.Label(frame, frames.front(), connectivity, config.min_component_area),
                      labeler.active_pixels(), width, height, config.min_component_area == 1);
    }
  }

  bootstrap::perception::LearningPeriod period(config, width, height);
  period.BeginEpisode();
  size_t next = 0;
  for (int i = 0; period.phase() != bootstrap::perception::LearningPeriod::Phase::kDone; ++i) {
    if (i % episode_frames == 0) period.BeginEpisode();
    period.Observe(frames[next]);
    next = (next + 1) % frames.size();
  }
  auto perceiver = period.Finish();
  if (!perceiver.ok()) return 0;
  (*perceiver)->BeginEpisode();
  for (size_t i = 0; i < 2 * frames.size(); ++i) {
    if (i % episode_frames == 0) (*perceiver)->BeginEpisode();
    (*perceiver)->Observe(frames[(next + i) % frames.size()]);
    P2P_CHECK((*perceiver)->surface_values().size() ==
              (*perceiver)->surface_variable_names().size());
  }
  return 0;
}
