#include "agent/learning/perceived_world.h"

namespace bootstrap::learning {

PerceivedWorld::PerceivedWorld(PixelWorld& world, Perceiver* perceiver)
    : world_(world), perceiver_(perceiver) {}

const std::vector<std::string>& PerceivedWorld::surface_variable_names() const {
  return perceiver_ ? perceiver_->surface_variable_names() : no_names_;
}

std::span<const double> PerceivedWorld::surface_values() const {
  if (!perceiver_) return {};
  return perceiver_->surface_values();
}

EpisodeEnd PerceivedWorld::end() const {
  if (world_.terminated()) return EpisodeEnd::kTerminated;
  if (world_.truncated()) return EpisodeEnd::kTruncated;
  return EpisodeEnd::kContinuing;
}

p2p::Status PerceivedWorld::Reset(std::optional<uint64_t> seed) {
  if (auto s = world_.Reset(seed); !s.ok()) return s;
  if (perceiver_) {
    perceiver_->BeginEpisode();
    perceiver_->Observe(world_.frame());
  }
  return p2p::Status::Ok();
}

p2p::Status PerceivedWorld::Step(Action action) {
  if (auto s = world_.Step(action); !s.ok()) return s;
  if (perceiver_) perceiver_->Observe(world_.frame());
  return p2p::Status::Ok();
}

}  // namespace bootstrap::learning
