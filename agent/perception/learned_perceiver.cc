#include "agent/perception/learned_perceiver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "pong/common/check.h"

namespace bootstrap::perception {

TrackerSet::Params TrackerParamsFrom(const PerceptionConfig& config, int width, int height) {
  TrackerSet::Params p;
  p.delta = config.delta;
  p.max_area_ratio = config.max_area_ratio;
  p.persistence = config.persistence;
  p.frame_width = width;
  p.frame_height = height;
  p.tracker.position_tolerance = config.position_tolerance;
  p.tracker.shape_tolerance = config.shape_tolerance;
  p.tracker.change_confirmation = config.change_confirmation;
  return p;
}

LearnedPerceiver::LearnedPerceiver(const PerceptionConfig& config, p2p::BitFrame background,
                                   std::vector<ObjectModel> objects)
    : config_(config),
      background_(std::move(background)),
      objects_(std::move(objects)),
      variables_(SurfaceVariablesOf(objects_)),
      trackers_(TrackerParamsFrom(config, background_.width(), background_.height())),
      bound_id_(objects_.size(), -1) {
  P2P_CHECK(config.Validate().ok());
  for (const SurfaceVariable& v : variables_) names_.push_back(v.name);
  for (const ObjectModel& object : objects_) {
    const PerceptSet& s = object.static_percepts;
    learned_sides_.push_back(
        s.Contains(Percept::kArea) && s.Contains(Percept::kPerimeter)
            ? std::optional(RectangleSides(object.values[static_cast<size_t>(Percept::kArea)],
                                           object.values[static_cast<size_t>(Percept::kPerimeter)]))
            : std::nullopt);
  }
  values_.assign(variables_.size(), std::numeric_limits<double>::quiet_NaN());
}

void LearnedPerceiver::BeginEpisode() {
  trackers_.Clear();
  std::fill(bound_id_.begin(), bound_id_.end(), -1);
  std::fill(values_.begin(), values_.end(), std::numeric_limits<double>::quiet_NaN());
}

const Tracker* LearnedPerceiver::TrackerOf(size_t object) const {
  const int id = bound_id_[object];
  return id < 0 ? nullptr : trackers_.Find(id);
}

Tracker* LearnedPerceiver::MutableTrackerOf(size_t object) {
  const int id = bound_id_[object];
  if (id < 0) return nullptr;
  return trackers_.Find(id);
}

void LearnedPerceiver::SplitContacts(p2p::BitFrameView frame) {
  // The objects whose tracker took a component this step, before any is located.
  supported_.clear();
  for (size_t k = 0; k < objects_.size(); ++k) {
    const Tracker* t = TrackerOf(k);
    if (t != nullptr && t->missed_steps() == 0 && t->clean_observations() > 0) {
      supported_.push_back(k);
    }
  }
  for (size_t k : supported_) {
    const Tracker& t = *TrackerOf(k);
    const BoundingBox box = t.last_box();
    const bool merged = t.last_support() == SupportKind::kMerged;
    group_.assign(1, k);
    for (size_t m = 0; m < objects_.size(); ++m) {
      const Tracker* u = TrackerOf(m);
      if (m != k && u != nullptr && u->missed_steps() > 0 && u->clean_observations() > 0 &&
          u->last_box().Intersects(box, config_.delta)) {
        group_.push_back(m);
      }
    }
    // A clean component near no lost object is the object alone.
    if (!merged && group_.size() == 1) continue;
    placements_.clear();
    for (size_t m : group_) {
      const Tracker& u = *TrackerOf(m);
      const ObjectModel& object = objects_[m];
      const PerceptSet& s = object.static_percepts;
      ContactObject o;
      o.width = u.clean_box().width;
      o.height = u.clean_box().height;
      if (const auto& sides = learned_sides_[m]) {
        // The learned shape, oriented as the last clean box.
        const bool wide = o.width > o.height;
        o.width = wide ? sides->long_side : sides->short_side;
        o.height = wide ? sides->short_side : sides->long_side;
      }
      if (s.Contains(Percept::kX)) {
        o.pinned_left = static_cast<int>(
            std::lround(object.values[static_cast<size_t>(Percept::kX)] - (o.width - 1) / 2.0));
      }
      if (s.Contains(Percept::kY)) {
        o.pinned_top = static_cast<int>(
            std::lround(object.values[static_cast<size_t>(Percept::kY)] - (o.height - 1) / 2.0));
      }
      const double steps = std::max(u.missed_steps(), 1);
      o.predicted_x = u.values()[static_cast<size_t>(Percept::kX)] + steps * u.velocity_x();
      o.predicted_y = u.values()[static_cast<size_t>(Percept::kY)] + steps * u.velocity_y();
      placements_.push_back(o);
    }
    splitter_.Split(frame, background_, box, config_.min_component_area, placements_);
    for (size_t i = 0; i < group_.size(); ++i) {
      if (placements_[i].placed) MutableTrackerOf(group_[i])->Locate(placements_[i].box);
    }
  }
}

void LearnedPerceiver::BindNewTrackers() {
  const IdentityTolerance tolerance{config_.identity_position_tolerance,
                                    config_.identity_shape_tolerance};
  // Greedy by identity distance: bind the closest free (tracker, object) pair first.
  while (true) {
    const Tracker* best_tracker = nullptr;
    size_t best_object = 0;
    double best = std::numeric_limits<double>::infinity();
    for (const Tracker& t : trackers_.trackers()) {
      if (t.missed_steps() != 0 || t.last_support() != SupportKind::kClean) continue;
      if (std::find(bound_id_.begin(), bound_id_.end(), t.id()) != bound_id_.end()) continue;
      for (size_t k = 0; k < objects_.size(); ++k) {
        if (bound_id_[k] >= 0) continue;
        const std::optional<double> d = IdentityDistance(objects_[k], t.values(), tolerance);
        if (d && *d < best) {
          best = *d;
          best_tracker = &t;
          best_object = k;
        }
      }
    }
    if (best_tracker == nullptr) return;
    bound_id_[best_object] = best_tracker->id();
  }
}

void LearnedPerceiver::Observe(p2p::BitFrameView frame) {
  trackers_.Update(
      labeler_.Label(frame, background_, config_.connectivity, config_.min_component_area));

  // Objects whose tracker was retired lose their identity binding; new trackers may claim it.
  for (size_t k = 0; k < objects_.size(); ++k) {
    if (bound_id_[k] >= 0 && TrackerOf(k) == nullptr) bound_id_[k] = -1;
  }
  BindNewTrackers();
  if (config_.track_through_contact) SplitContacts(frame);

  for (size_t v = 0; v < variables_.size(); ++v) {
    const Tracker* t = TrackerOf(variables_[v].object);
    values_[v] = t != nullptr ? t->values()[static_cast<size_t>(variables_[v].percept)]
                              : std::numeric_limits<double>::quiet_NaN();
  }
}

FrameEvidence LearnedPerceiver::Evidence() const {
  FrameEvidence e;
  for (const Tracker& t : trackers_.trackers()) {
    if (t.missed_steps() != 0) continue;
    if (std::find(bound_id_.begin(), bound_id_.end(), t.id()) != bound_id_.end()) continue;
    if (t.supported_steps() <= e.unclaimed_support) continue;
    e.unclaimed_tracker = t.id();
    e.unclaimed_support = t.supported_steps();
    e.unclaimed_values = t.values();
    e.unclaimed_static = t.clean_observations() >= config_.change_confirmation &&
                         t.static_percepts().Contains(Percept::kX) &&
                         t.static_percepts().Contains(Percept::kY);
  }
  for (size_t k = 0; k < objects_.size() && e.drifting_object < 0; ++k) {
    const Tracker* t = TrackerOf(k);
    if (t == nullptr || t->missed_steps() != 0 || t->last_support() != SupportKind::kClean) {
      continue;
    }
    for (Percept p : kAllPercepts) {
      if (!objects_[k].static_percepts.Contains(p)) continue;
      const auto i = static_cast<size_t>(p);
      const double learned = objects_[k].values[i];
      const bool position = p == Percept::kX || p == Percept::kY;
      const double tolerance =
          position ? config_.position_tolerance : config_.shape_tolerance * std::abs(learned);
      if (std::abs(t->values()[i] - learned) > tolerance) {
        e.drifting_object = static_cast<int>(k);
        e.drifting_percept = p;
        e.drifting_value = t->values()[i];
        e.learned_value = learned;
        break;
      }
    }
  }
  return e;
}

}  // namespace bootstrap::perception
