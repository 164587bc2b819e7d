#pragma once

// WatchedPerceiver: a LearnedPerceiver whose every frame also feeds a ChangeDetector
// (change_detector.h), so that the agent notices, while it plays, that its model stopped
// explaining the frames. It perceives exactly as the perceiver it wraps: the surface values
// are the same, frame for frame. Borrows the perceiver. Not thread-safe.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/core/perceiver.h"
#include "agent/perception/change_detector.h"
#include "agent/perception/learned_perceiver.h"

namespace bootstrap::perception {

class WatchedPerceiver final : public Perceiver {
 public:
  WatchedPerceiver(LearnedPerceiver& perceiver, const ChangeDetectorConfig& config)
      : perceiver_(perceiver), detector_(config) {}

  void BeginEpisode() override {
    perceiver_.BeginEpisode();
    detector_.BeginEpisode();
  }
  void Observe(p2p::BitFrameView frame) override {
    ++frames_;
    perceiver_.Observe(frame);
    detector_.Observe(perceiver_.Evidence());
  }
  const std::vector<std::string>& surface_variable_names() const override {
    return perceiver_.surface_variable_names();
  }
  std::span<const double> surface_values() const override { return perceiver_.surface_values(); }

  // The first change noticed since construction, if any.
  const std::optional<ChangeNotice>& notice() const { return detector_.notice(); }
  // Frames observed since construction (ChangeNotice::frame counts the same frames).
  int64_t frames() const { return frames_; }

 private:
  LearnedPerceiver& perceiver_;
  ChangeDetector detector_;
  int64_t frames_ = 0;
};

}  // namespace bootstrap::perception
