#include "agent/perception/change_detector.h"

#include <cstdio>

#include "pong/common/check.h"

namespace bootstrap::perception {

p2p::Status ChangeDetectorConfig::Validate() const {
  if (unclaimed_frames < 1) {
    return p2p::InvalidArgument("change detector: unclaimed_frames must be >= 1, got " +
                                std::to_string(unclaimed_frames));
  }
  if (drift_frames < 1) {
    return p2p::InvalidArgument("change detector: drift_frames must be >= 1, got " +
                                std::to_string(drift_frames));
  }
  return p2p::Status::Ok();
}

std::string ChangeSignalName(ChangeSignal signal) {
  switch (signal) {
    case ChangeSignal::kNewObject:
      return "new-object";
    case ChangeSignal::kBackground:
      return "background";
    case ChangeSignal::kStaticDrift:
      return "static-drift";
  }
  P2P_CHECK_MSG(false, "unknown ChangeSignal");
  return "";
}

ChangeDetector::ChangeDetector(const ChangeDetectorConfig& config) : config_(config) {
  P2P_CHECK(config.Validate().ok());
}

void ChangeDetector::BeginEpisode() {
  episode_frame_ = -1;
  drift_run_ = 0;
  drift_object_ = -1;
}

std::optional<ChangeNotice> ChangeDetector::Observe(const FrameEvidence& e) {
  const int64_t frame = frames_++;
  ++episode_frame_;
  if (notice_) return std::nullopt;
  if (e.drifting_object >= 0 && e.drifting_object == drift_object_) {
    ++drift_run_;
  } else {
    drift_object_ = e.drifting_object;
    drift_run_ = e.drifting_object >= 0 ? 1 : 0;
  }
  const auto& v = e.unclaimed_values;
  if (e.unclaimed_tracker >= 0 && e.unclaimed_support >= config_.unclaimed_frames) {
    const ChangeSignal signal =
        e.unclaimed_static ? ChangeSignal::kBackground : ChangeSignal::kNewObject;
    char what[160];
    std::snprintf(what, sizeof(what),
                  "an unclaimed %s component (x %.1f, y %.1f, area %.0f, perimeter %.0f) "
                  "supported on %d frames",
                  e.unclaimed_static ? "static" : "moving", v[0], v[1], v[2], v[3],
                  e.unclaimed_support);
    notice_ = ChangeNotice{signal, frame, episode_frame_, what};
  } else if (drift_run_ >= config_.drift_frames) {
    char what[160];
    std::snprintf(what, sizeof(what),
                  "static percept %s of object %d at %.1f (learned %.1f) on %d clean frames",
                  std::string(PerceptName(e.drifting_percept)).c_str(), e.drifting_object,
                  e.drifting_value, e.learned_value, drift_run_);
    notice_ = ChangeNotice{ChangeSignal::kStaticDrift, frame, episode_frame_, what};
  }
  return notice_;
}

}  // namespace bootstrap::perception
