#include "agent/perception/perception_learner.h"

#include <string>

#include "agent/perception/object_discovery.h"
#include "common/check.h"

namespace bootstrap::perception {

PerceptionLearner::PerceptionLearner(const PerceptionConfig& config, int width, int height)
    : config_(config), width_(width), height_(height), background_model_(width, height) {
  P2P_CHECK(config.Validate().ok());
}

void PerceptionLearner::BeginEpisode() {
  if (trackers_) trackers_->Clear();
}

void PerceptionLearner::Observe(p2p::BitFrameView frame) {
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
      P2P_CHECK_MSG(false, "PerceptionLearner::Observe after the learning period");
  }
}

std::vector<Tracker> PerceptionLearner::TrackingTrackers() const {
  std::vector<Tracker> all;
  if (!trackers_) return all;
  all = trackers_->retired();
  all.insert(all.end(), trackers_->trackers().begin(), trackers_->trackers().end());
  return all;
}

p2p::Result<std::unique_ptr<LearnedPerceiver>> PerceptionLearner::Finish() const {
  P2P_CHECK_MSG(phase_ == Phase::kDone, "PerceptionLearner::Finish before the period ended");
  DiscoveryParams params;
  params.min_tracker_observations = config_.min_tracker_observations;
  params.min_presence = config_.min_presence;
  // Trackers' means are nearly noise-free: objects are grouped with the tight shape tolerance.
  params.identity = {config_.identity_position_tolerance, config_.shape_tolerance};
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

}  // namespace bootstrap::perception
