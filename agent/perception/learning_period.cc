#include "agent/perception/learning_period.h"

#include <string>

#include "agent/perception/babbler.h"
#include "agent/perception/object_discovery.h"
#include "pong/common/check.h"

namespace bootstrap::perception {

LearningPeriod::LearningPeriod(const PerceptionConfig& config, int width, int height)
    : config_(config),
      width_(width),
      height_(height),
      background_model_(width, height, config.background_max_off_run) {
  P2P_CHECK(config.Validate().ok());
}

void LearningPeriod::BeginEpisode() {
  if (trackers_) trackers_->Clear();
}

void LearningPeriod::Observe(p2p::BitFrameView frame) {
  P2P_CHECK(frame.width() == width_ && frame.height() == height_);
  switch (phase_) {
    case Phase::kBackground:
      background_model_.Observe(frame);
      if (background_model_.frames() >= config_.background_steps) {
        background_ = background_model_.Mode();
        TrackerSet::Params params = TrackerParamsFrom(config_, width_, height_);
        params.keep_retired = true;
        trackers_.emplace(params);
        phase_ = Phase::kTracking;
      }
      break;
    case Phase::kTracking: {
      trackers_->Update(
          labeler_.Label(frame, *background_, config_.connectivity, config_.min_component_area));
      if (++tracking_frames_ >= config_.tracking_steps) phase_ = Phase::kDone;
      break;
    }
    case Phase::kDone:
      P2P_CHECK_MSG(false, "LearningPeriod::Observe after the learning period");
  }
}

std::vector<Tracker> LearningPeriod::TrackingTrackers() const {
  std::vector<Tracker> all;
  if (!trackers_) return all;
  all = trackers_->retired();
  all.insert(all.end(), trackers_->trackers().begin(), trackers_->trackers().end());
  return all;
}

p2p::Result<std::unique_ptr<LearnedPerceiver>> LearningPeriod::Finish() const {
  P2P_CHECK_MSG(phase_ == Phase::kDone, "LearningPeriod::Finish before the period ended");
  DiscoveryParams params;
  params.min_tracker_observations = config_.min_tracker_observations;
  params.min_presence = config_.min_presence;
  // Trackers' means are nearly noise-free: objects are grouped with the tight shape tolerance.
  params.identity = {config_.identity_position_tolerance, config_.shape_tolerance};
  params.count_instances = config_.count_instances;
  const std::vector<Tracker> trackers = TrackingTrackers();
  std::vector<ObjectModel> objects = DiscoverObjects(trackers, tracking_frames_, width_, params);
  if (objects.empty()) {
    return p2p::FailedPrecondition("perception found no persistent object in " +
                                   std::to_string(tracking_frames_) + " tracking frames (" +
                                   std::to_string(trackers.size()) +
                                   " trackers): did anything move during the learning period?");
  }
  return std::make_unique<LearnedPerceiver>(config_, *background_, std::move(objects));
}

p2p::Result<std::unique_ptr<LearnedPerceiver>> LearnPerception(PixelWorld& world, p2p::Rng& rng,
                                                               const PerceptionConfig& config) {
  if (p2p::Status s = config.Validate(); !s.ok()) return s;
  if (p2p::Status s = world.Reset(); !s.ok()) return s;
  const int width = world.frame().width();
  const int height = world.frame().height();
  if (width <= 0 || height <= 0) return p2p::InvalidArgument("the world's frame is empty");

  LearningPeriod period(config, width, height);
  Babbler babbler(height, config.hold_min_fraction, config.hold_max_fraction);
  period.BeginEpisode();
  babbler.BeginEpisode();
  period.Observe(world.frame());
  while (period.phase() != LearningPeriod::Phase::kDone) {
    if (world.episode_over()) {
      if (p2p::Status s = world.Reset(); !s.ok()) return s;
      period.BeginEpisode();
      babbler.BeginEpisode();
    } else {
      const auto actions = period.phase() == LearningPeriod::Phase::kBackground
                               ? Babbler::BackgroundActions()
                               : Babbler::TrackingActions();
      if (p2p::Status s = world.Step(babbler.Next(actions, rng)); !s.ok()) return s;
    }
    if (world.frame().width() != width || world.frame().height() != height) {
      return p2p::InvalidArgument("the world's frame size changed during the learning period");
    }
    period.Observe(world.frame());
  }
  return period.Finish();
}

}  // namespace bootstrap::perception
