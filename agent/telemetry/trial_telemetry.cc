#include "agent/telemetry/trial_telemetry.h"

#include <cmath>

#include "agent/learning/qualitative.h"
#include "agent/learning/qualitative_agent.h"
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

pong::telemetry::v1::Qual WireQual(double value, double tolerance) {
  if (std::isnan(value)) return pong::telemetry::v1::QUAL_NONE;
  switch (learning::Qualify(value, tolerance)) {
    case learning::Qual::kNeg:
      return pong::telemetry::v1::QUAL_NEG;
    case learning::Qual::kZero:
      return pong::telemetry::v1::QUAL_ZERO;
    case learning::Qual::kPos:
      return pong::telemetry::v1::QUAL_POS;
  }
  return pong::telemetry::v1::QUAL_NONE;
}

}  // namespace

TrialTelemetry::TrialTelemetry(TelemetryPublisher& publisher, PixelWorld& world,
                               const pong::client::Observation& observation, uint64_t world_id,
                               Perceiver& perceiver, std::string agent, uint64_t agent_seed,
                               std::string trial)
    : publisher_(publisher),
      observation_(observation),
      inner_perceiver_(perceiver),
      world_(world),
      perceiver_(*this),
      topic_(TelemetryPublisher::Topic(world_id)),
      trial_topic_(trial) {
  message_.set_world_id(world_id);
  message_.set_agent(std::move(agent));
  message_.set_agent_seed(agent_seed);
  message_.set_trial(std::move(trial));
}

void TrialTelemetry::AttachAgent(const learning::Agent& agent) {
  agent_ = &agent;
  if (const auto* qualitative = dynamic_cast<const learning::QualitativeAgent*>(&agent)) {
    derived_.emplace(inner_perceiver_.surface_variable_names());
    tolerance_ = qualitative->qualitative_config().tolerance;
  }
  learned_due_ = true;
}

void TrialTelemetry::EpisodeEnded(const EpisodeRecord& record,
                                  const learning::RefinementReport* refinement) {
  if (refinement == nullptr) return;
  refinement_ = *refinement;
  refined_after_ = record.episode;
  learned_due_ = true;
}

p2p::Status TrialTelemetry::World::Reset(std::optional<uint64_t> seed) {
  last_action_.reset();
  return inner_.Reset(seed);
}

p2p::Status TrialTelemetry::World::Step(Action action) {
  last_action_ = action;
  return inner_.Step(action);
}

void TrialTelemetry::Observer::BeginEpisode() {
  owner_.inner_perceiver_.BeginEpisode();
  if (owner_.derived_) owner_.derived_->BeginEpisode();
  owner_.derived_stale_ = false;
  owner_.learned_due_ = true;
}

void TrialTelemetry::Observer::Observe(p2p::BitFrameView frame) {
  owner_.inner_perceiver_.Observe(frame);
  owner_.PublishPerceived();
}

void TrialTelemetry::PublishOnWanted(bool world_wanted, bool trial_wanted) {
  if (world_wanted) publisher_.Publish(topic_, message_);
  if (trial_wanted) publisher_.Publish(trial_topic_, message_);
}

void TrialTelemetry::BuildLearned() {
  auto& learned = *message_.mutable_learned();
  learned.Clear();
  const auto& surface = inner_perceiver_.surface_variable_names();
  for (const auto& name : surface) learned.add_surface_variables(name);
  if (derived_) {
    for (const auto& name : derived_->names()) learned.add_derived_variables(name);
  }
  if (agent_ != nullptr) {
    for (auto& name : agent_->VariablesInUse()) learned.add_variables_in_use(std::move(name));
  }
  if (const auto* perceiver =
          dynamic_cast<const perception::LearnedPerceiver*>(&inner_perceiver_)) {
    const auto& background = perceiver->background();
    learned.set_width(static_cast<uint32_t>(background.width()));
    learned.set_height(static_cast<uint32_t>(background.height()));
    learned.set_background(background.bytes().data(), background.bytes().size());
    for (const auto& model : perceiver->objects()) {
      auto& object = *learned.add_objects();
      object.set_name(model.name);
      object.set_presence(model.presence);
      for (const auto percept : perception::kAllPercepts) {
        auto& p = *object.add_percepts();
        p.set_name(std::string(perception::PerceptName(percept)));
        p.set_is_static(model.static_percepts.Contains(percept));
        p.set_mean(model.values[static_cast<size_t>(percept)]);
      }
    }
  }
  if (refinement_) {
    auto& r = *learned.mutable_refinement();
    r.set_after_episode(static_cast<uint32_t>(refined_after_));
    r.set_method(refinement_->method == learning::RefinementMethod::kLeaveOneIn ? "leave-one-in"
                                                                                : "leave-one-out");
    for (const auto& c : refinement_->contributions) {
      auto& contribution = *r.add_contributions();
      contribution.set_variable(c.variable);
      contribution.set_mean_hits(c.mean_hits);
      contribution.set_kept(c.kept);
    }
    for (const auto& name : refinement_->kept) r.add_kept(name);
    for (const auto& name : refinement_->redundant) r.add_redundant(name);
    r.set_kept_all_fallback(refinement_->kept_all_fallback);
    r.set_evaluation_episodes(static_cast<uint32_t>(refinement_->evaluation_episodes));
  }
}

void TrialTelemetry::FillDerived(pong::telemetry::v1::Perceived& perceived) {
  perceived.clear_derived();
  if (!derived_) return;
  if (derived_stale_) derived_->BeginEpisode();  // missed frames: no derivative across them
  derived_stale_ = false;
  derived_->Update(inner_perceiver_.surface_values());
  const auto* qualitative = dynamic_cast<const learning::QualitativeAgent*>(agent_);
  const auto values = derived_->values();
  for (size_t i = 0; i < values.size(); ++i) {
    auto& value = *perceived.add_derived();
    value.set_name(derived_->names()[i]);
    value.set_value(values[i]);
    value.set_qual(WireQual(values[i], tolerance_));
    value.set_in_use(qualitative != nullptr && qualitative->enabled(static_cast<int>(i)));
  }
}

void TrialTelemetry::PublishPerceived() {
  const bool world_wanted = publisher_.Wanted(topic_);
  const bool trial_wanted = !trial_topic_.empty() && publisher_.Wanted(trial_topic_);
  if (!world_wanted && !trial_wanted) {
    // Nobody listens: nothing is built, and what a new subscriber needs first is due.
    learned_due_ = true;
    derived_stale_ = true;
    return;
  }
  if (learned_due_) {
    learned_due_ = false;
    BuildLearned();
    PublishOnWanted(world_wanted, trial_wanted);
  }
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
  FillDerived(perceived);
  PublishOnWanted(world_wanted, trial_wanted);
}

}  // namespace bootstrap::telemetry
