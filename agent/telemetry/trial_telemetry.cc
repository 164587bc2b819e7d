#include "agent/telemetry/trial_telemetry.h"

#include <cmath>
#include <utility>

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

// A qualitative value as the sink's int8: -1, 0, +1, or kNoQualitativeValue for NaN.
int8_t SignOf(double value, double tolerance) {
  if (std::isnan(value)) return kNoQualitativeValue;
  switch (learning::Qualify(value, tolerance)) {
    case learning::Qual::kNeg:
      return -1;
    case learning::Qual::kZero:
      return 0;
    case learning::Qual::kPos:
      return 1;
  }
  return kNoQualitativeValue;
}

}  // namespace

TrialTelemetry::TrialTelemetry(TelemetryPublisher* publisher, PixelWorld& world,
                               const pong::client::Observation& observation, uint64_t world_id,
                               Perceiver& perceiver, std::string agent, uint64_t agent_seed,
                               std::string trial, FrameSink* sink)
    : publisher_(publisher),
      sink_(sink),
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
  if (const auto* learned = dynamic_cast<const perception::LearnedPerceiver*>(&perceiver)) {
    for (const auto& model : learned->objects()) object_names_.push_back(model.name);
    objects_.resize(object_names_.size());
  }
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
  owner_.episode_start_ = true;
}

void TrialTelemetry::Observer::Observe(p2p::BitFrameView frame) {
  owner_.inner_perceiver_.Observe(frame);
  owner_.AfterFrame();
}

void TrialTelemetry::PublishOnWanted(bool world_wanted, bool trial_wanted) {
  if (world_wanted) publisher_->Publish(topic_, message_);
  if (trial_wanted) publisher_->Publish(trial_topic_, message_);
}

void TrialTelemetry::UpdateDerived() {
  if (!derived_) return;
  if (derived_stale_) derived_->BeginEpisode();  // missed frames: no derivative across them
  derived_stale_ = false;
  derived_->Update(inner_perceiver_.surface_values());
}

void TrialTelemetry::AfterFrame() {
  const bool world_wanted = publisher_ != nullptr && publisher_->Wanted(topic_);
  const bool trial_wanted =
      publisher_ != nullptr && !trial_topic_.empty() && publisher_->Wanted(trial_topic_);
  if (sink_ != nullptr || world_wanted || trial_wanted) UpdateDerived();
  if (sink_ != nullptr) FeedSink();
  if (!world_wanted && !trial_wanted) {
    // Nobody listens: nothing is built, and what a new subscriber needs first is due.
    learned_due_ = true;
    if (sink_ == nullptr) derived_stale_ = true;
    return;
  }
  PublishPerceived(world_wanted, trial_wanted);
}

void TrialTelemetry::FeedSink() {
  const auto* learned = dynamic_cast<const perception::LearnedPerceiver*>(&inner_perceiver_);
  for (size_t i = 0; i < objects_.size(); ++i) {
    const perception::Tracker* tracker = learned != nullptr ? learned->TrackerOf(i) : nullptr;
    TrackedObject& object = objects_[i];
    object = TrackedObject{};
    if (tracker == nullptr) continue;
    const auto& box = tracker->last_box();
    object = TrackedObject{.tracked = true,
                           .left = box.left,
                           .top = box.top,
                           .right = box.right(),
                           .bottom = box.bottom(),
                           .x = tracker->last_x(),
                           .y = tracker->last_y()};
  }
  const auto* qualitative = dynamic_cast<const learning::QualitativeAgent*>(agent_);
  if (episode_start_) {
    in_use_.clear();
    in_use_names_.clear();
    if (derived_ && qualitative != nullptr) {
      for (size_t i = 0; i < derived_->names().size(); ++i) {
        if (!qualitative->enabled(static_cast<int>(i))) continue;
        in_use_.push_back(static_cast<int>(i));
        in_use_names_.push_back(derived_->names()[i]);
      }
    }
    qualitative_.resize(in_use_.size());
  }
  if (derived_) {
    const auto values = derived_->values();
    for (size_t k = 0; k < in_use_.size(); ++k) {
      const double value = values[static_cast<size_t>(in_use_[k])];
      qualitative_[k] = SignOf(value, tolerance_);
    }
  }
  sink_->Perceived(PerceivedFrame{.episode_start = std::exchange(episode_start_, false),
                                  .object_names = object_names_,
                                  .objects = objects_,
                                  .variables = in_use_names_,
                                  .qualitative = qualitative_});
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

void TrialTelemetry::PublishPerceived(bool world_wanted, bool trial_wanted) {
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
