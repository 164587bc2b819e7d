#include "agent/runtime/client_environment.h"

#include <utility>

namespace bootstrap::runtime {

static_assert(static_cast<int>(Action::kUp) == static_cast<int>(pong::client::Action::kUp));
static_assert(static_cast<int>(Action::kDown) == static_cast<int>(pong::client::Action::kDown));
static_assert(static_cast<int>(Action::kSteady) == static_cast<int>(pong::client::Action::kSteady));
static_assert(kNumActions == pong::client::kNumActions);

pong::client::Action ToClientAction(Action action) {
  return static_cast<pong::client::Action>(static_cast<uint8_t>(action));
}

ClientEnvironment::ClientEnvironment(pong::client::Client& client, uint64_t world_id,
                                     Perceiver* perceiver)
    : client_(client), world_id_(world_id), perceiver_(perceiver) {}

const std::vector<std::string>& ClientEnvironment::surface_variable_names() const {
  return perceiver_ ? perceiver_->surface_variable_names() : no_names_;
}

std::span<const double> ClientEnvironment::surface_values() const {
  if (!perceiver_) return {};
  return perceiver_->surface_values();
}

learning::EpisodeEnd ClientEnvironment::end() const {
  if (observation_.terminated) return learning::EpisodeEnd::kTerminated;
  if (observation_.truncated) return learning::EpisodeEnd::kTruncated;
  return learning::EpisodeEnd::kContinuing;
}

p2p::Status ClientEnvironment::Reset(std::optional<uint64_t> seed) {
  auto first = client_.Reset(world_id_, seed);
  if (!first.ok()) return first.status();
  observation_ = std::move(first).value();
  if (perceiver_) {
    perceiver_->BeginEpisode();
    perceiver_->Observe(observation_.frame());
  }
  return p2p::Status::Ok();
}

p2p::Status ClientEnvironment::Step(Action action) {
  if (auto s = client_.Step(world_id_, ToClientAction(action), observation_); !s.ok()) return s;
  if (perceiver_) perceiver_->Observe(observation_.frame());
  return p2p::Status::Ok();
}

}  // namespace bootstrap::runtime
