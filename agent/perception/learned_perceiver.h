#pragma once

// LearnedPerceiver: the Perceiver that LearnPerception (learning_period.h) returns. It holds what
// the learning period found (the static-world model and the persistent objects) and, per frame:
// active pixels against the background, components (minus those below min_component_area),
// trackers (TrackerSet), identities (each new tracker is bound to the unclaimed object whose
// static percepts it matches best, IdentityDistance), and the surface values.
//
// A surface value is the bound tracker's current percept (tracker.h), held while the tracker
// coasts without support; NaN while no live tracker carries the object. While objects touch
// (the puck and a paddle form one component), track_through_contact (perception_config.h)
// splits the component with the objects' shapes (contact_split.h): the tracker that took the
// component and the bound trackers it may have absorbed (those that found no support this step
// and whose last box lies within delta of it) are placed in it and located there
// (Tracker::Locate), when the component is merged or such a lost tracker is near (a puck that
// adds a single row to a paddle is not "merged" by the tracker set's growth test). A lost
// object whose rectangle covers fewer than min_component_area pixels no other object claimed
// is not there (hidden behind the paddle, or gone) and keeps coasting.
// Without it, their positions are held at the last clean values. S and D are fixed after
// learning.

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/core/perceiver.h"
#include "agent/perception/change_detector.h"
#include "agent/perception/components.h"
#include "agent/perception/contact_split.h"
#include "agent/perception/object_discovery.h"
#include "agent/perception/object_model.h"
#include "agent/perception/perception_config.h"
#include "agent/perception/tracker_set.h"
#include "pong/common/bit_frame.h"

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
  // Every live tracker after the last frame, bound to a learned object or not (a new object
  // in the field has a tracker but no identity).
  const std::vector<Tracker>& trackers() const { return trackers_.trackers(); }
  // What the learned model did not explain in the last frame (change_detector.h): the
  // longest-supported tracker no object claims, and the first object whose clean tracker has a
  // static percept beyond the learning period's tolerance (position_tolerance px,
  // shape_tolerance x the value) of its learned value. Reads only; the frame's values do not
  // depend on it.
  FrameEvidence Evidence() const;

 private:
  void BindNewTrackers();
  // Locates the objects of every merged component (the class comment).
  void SplitContacts(p2p::BitFrameView frame);
  Tracker* MutableTrackerOf(size_t object);

  PerceptionConfig config_;
  p2p::BitFrame background_;
  std::vector<ObjectModel> objects_;
  std::vector<SurfaceVariable> variables_;
  std::vector<std::string> names_;
  std::vector<double> values_;
  ComponentLabeler labeler_;
  ContactSplitter splitter_;
  // Per object: its learned rectangle (RectangleSides of its static area and perimeter), when
  // both are static percepts; fixed after learning, so derived once.
  std::vector<std::optional<RectangleSidesResult>> learned_sides_;
  std::vector<size_t> supported_;  // scratch of SplitContacts
  std::vector<size_t> group_;
  std::vector<ContactObject> placements_;
  TrackerSet trackers_;
  std::vector<int> bound_id_;  // per object: id of its tracker, -1 when none
};

}  // namespace bootstrap::perception
