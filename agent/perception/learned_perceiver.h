#pragma once

// LearnedPerceiver: the Perceiver that LearnPerception (learning_period.h) returns. It holds what the
// learning period found (the static-world model and the persistent objects) and, per frame:
// active pixels against the background, components (minus those below min_component_area),
// trackers (TrackerSet), identities (each new tracker is bound to the unclaimed object whose
// static percepts it matches best, IdentityDistance), and the surface values.
//
// A surface value is the bound tracker's current percept (tracker.h: held at the last clean
// value while the object is merged with another, held while the tracker coasts without
// support); NaN while no live tracker carries the object. S and D are fixed after learning.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "agent/core/perceiver.h"
#include "agent/perception/components.h"
#include "agent/perception/object_discovery.h"
#include "agent/perception/object_model.h"
#include "agent/perception/perception_config.h"
#include "agent/perception/tracker_set.h"
#include "common/bit_frame.h"

namespace bootstrap::perception {

// TrackerSet parameters from a config, for frames of width x height.
TrackerSet::Params TrackerParamsFrom(const PerceptionConfig& config, int width, int height);

class LearnedPerceiver final : public Perceiver {
 public:
  // A perceiver for frames the size of `background` (the learned per-pixel mode) that tracks
  // `objects` (in DiscoverObjects' order). `config` must be valid (CHECK).
  LearnedPerceiver(const PerceptionConfig& config, p2p::BitFrame background,
                   std::vector<ObjectModel> objects);

  void BeginEpisode() override;
  // Allocates nothing once the tracker count has peaked. The frame must have the
  // background's size (CHECK).
  void Observe(p2p::BitFrameView frame) override;
  const std::vector<std::string>& surface_variable_names() const override { return names_; }
  std::span<const double> surface_values() const override { return values_; }

  // What was learned.
  const p2p::BitFrame& background() const { return background_; }
  const std::vector<ObjectModel>& objects() const { return objects_; }
  const std::vector<SurfaceVariable>& surface_variables() const { return variables_; }

  // The live tracker carrying object `object`'s identity in the last frame, or nullptr.
  const Tracker* TrackerOf(size_t object) const;

 private:
  void BindNewTrackers();

  PerceptionConfig config_;
  p2p::BitFrame background_;
  std::vector<ObjectModel> objects_;
  std::vector<SurfaceVariable> variables_;
  std::vector<std::string> names_;
  std::vector<double> values_;
  ComponentLabeler labeler_;
  TrackerSet trackers_;
  std::vector<int> bound_id_;  // per object: id of its tracker, -1 when none
};

}  // namespace bootstrap::perception
