#include "agent/telemetry/trial_telemetry.h"

#include "agent/perception/learned_perceiver.h"

namespace bootstrap::telemetry {
namespace {

// pong.v1.Action's numbers (docs/protocol.md, "Actions on the wire").
int WireAction(std::optional<Action> action) {
  if (!action) return 0;
  switch (*action) {
    case Action::kUp:
      return 1;
    case Action::kDown:
      return 2;
    case Action::kSteady:
      return 3;
  }
  return 0;
}

}  // namespace

TrialTelemetry::TrialTelemetry(TelemetryPublisher& publisher, PixelWorld& world,
                               const pong::client::Observation& observation, uint64_t world_id,
                               Perceiver& perceiver, std::string agent, uint64_t agent_seed)
    : publisher_(publisher),
      observation_(observation),
      inner_perceiver_(perceiver),
      world_(world),
      perceiver_(*this),
      topic_(TelemetryPublisher::Topic(world_id)) {
  message_.set_world_id(world_id);
  message_.set_agent(std::move(agent));
  message_.set_agent_seed(agent_seed);
}

p2p::Status TrialTelemetry::World::Reset(std::optional<uint64_t> seed) {
  last_action_.reset();
  return inner_.Reset(seed);
}

p2p::Status TrialTelemetry::World::Step(Action action) {
  last_action_ = action;
  return inner_.Step(action);
}

void TrialTelemetry::Observer::Observe(p2p::BitFrameView frame) {
  owner_.inner_perceiver_.Observe(frame);
  owner_.PublishPerceived();
}

void TrialTelemetry::PublishPerceived() {
  if (!publisher_.Wanted(topic_)) return;
  auto& perceived = *message_.mutable_perceived();
  perceived.set_episode(observation_.episode);
  perceived.set_step(observation_.step);
  perceived.set_action(WireAction(world_.last_action()));
  perceived.set_reward(observation_.reward);
  perceived.clear_objects();
  if (const auto* learned = dynamic_cast<const perception::LearnedPerceiver*>(&inner_perceiver_)) {
    for (size_t i = 0; i < learned->objects().size(); ++i) {
      auto& object = *perceived.add_objects();
      object.set_name(learned->objects()[i].name);
      const perception::Tracker* tracker = learned->TrackerOf(i);
      object.set_tracked(tracker != nullptr);
      if (tracker == nullptr) continue;
      const auto& box = tracker->last_box();
      object.mutable_box()->set_left(box.left);
      object.mutable_box()->set_top(box.top);
      object.mutable_box()->set_right(box.right());
      object.mutable_box()->set_bottom(box.bottom());
      object.set_centroid_x(tracker->last_x());
      object.set_centroid_y(tracker->last_y());
    }
  }
  perceived.clear_surface();
  const auto& names = inner_perceiver_.surface_variable_names();
  const auto values = inner_perceiver_.surface_values();
  for (size_t i = 0; i < names.size() && i < values.size(); ++i) {
    auto& value = *perceived.add_surface();
    value.set_name(names[i]);
    value.set_value(values[i]);
  }
  publisher_.Publish(topic_, message_);
}

}  // namespace bootstrap::telemetry
