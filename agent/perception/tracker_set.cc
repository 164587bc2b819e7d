#include "agent/perception/tracker_set.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "pong/common/check.h"

namespace bootstrap::perception {

TrackerSet::TrackerSet(const Params& params) : params_(params) {
  P2P_CHECK(params.delta > 0 && params.max_area_ratio >= 1 && params.persistence >= 0);
  P2P_CHECK(params.frame_width > 0 && params.frame_height > 0);
  P2P_CHECK(params.tracker.change_confirmation >= 1 &&
            params.tracker.change_confirmation <= Tracker::kMaxConfirmation);
  trackers_.reserve(32);
}

void TrackerSet::Clear() {
  if (params_.keep_retired) {
    for (Tracker& t : trackers_) retired_.push_back(t);
  }
  trackers_.clear();
}

const Tracker* TrackerSet::Find(int id) const {
  for (const Tracker& t : trackers_) {
    if (t.id() == id) return &t;
  }
  return nullptr;
}

Tracker* TrackerSet::Find(int id) { return const_cast<Tracker*>(std::as_const(*this).Find(id)); }

SupportKind TrackerSet::EdgeKind(const Component& c) const {
  return c.TouchesBorder(params_.frame_width, params_.frame_height) ? SupportKind::kClipped
                                                                    : SupportKind::kClean;
}

double TrackerSet::Distance(const Component& c, const Tracker& t) const {
  const double a = c.area;
  const double b = t.last_area();
  // A clipped component may be any part of its object: only growth is gated.
  const bool clipped = c.TouchesBorder(params_.frame_width, params_.frame_height);
  if (a > params_.max_area_ratio * b || (!clipped && b > params_.max_area_ratio * a)) {
    return std::numeric_limits<double>::infinity();
  }
  const double steps = t.missed_steps() + 1;
  const double delta = params_.delta;
  // hypot(x, y) >= max(|x|, |y|), also as rounded (|x| is a double no greater than the exact
  // value), so a distance with a coordinate beyond delta is beyond it too and needs no hypot:
  // the pairs of a paddle and the other paddle's tracker, of the puck and a far paddle's.
  auto within = [delta](double dx, double dy) {
    return std::abs(dx) <= delta && std::abs(dy) <= delta;
  };
  const double dx_last = c.centroid_x - t.last_x();
  const double dy_last = c.centroid_y - t.last_y();
  const double dx_moved = c.centroid_x - (t.last_x() + steps * t.velocity_x());
  const double dy_moved = c.centroid_y - (t.last_y() + steps * t.velocity_y());
  double d = std::numeric_limits<double>::infinity();
  if (within(dx_last, dy_last)) d = std::hypot(dx_last, dy_last);
  if (within(dx_moved, dy_moved)) d = std::min(d, std::hypot(dx_moved, dy_moved));
  return d <= delta ? d : std::numeric_limits<double>::infinity();
}

void TrackerSet::Update(std::span<const Component> components) {
  ++step_;
  const size_t n = components.size();
  const size_t m = trackers_.size();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  best_tracker_.assign(n, -1);
  best_component_.assign(m, -1);
  best_distance_.assign(n, kInf);
  matched_.assign(m, 0);

  // Nearest gated tracker of each component and nearest gated component of each tracker.
  for (size_t j = 0; j < m; ++j) {
    double best = kInf;
    for (size_t i = 0; i < n; ++i) {
      const double d = Distance(components[i], trackers_[j]);
      if (d == kInf) continue;
      if (d < best) {
        best = d;
        best_component_[j] = static_cast<int>(i);
      }
      if (d < best_distance_[i]) {
        best_distance_[i] = d;
        best_tracker_[i] = static_cast<int>(j);
      }
    }
  }
  for (size_t j = 0; j < m; ++j) {
    const int i = best_component_[j];
    if (i >= 0 && best_tracker_[i] == static_cast<int>(j)) matched_[j] = 1;
  }

  // Update the matched trackers, then the lost ones, then start trackers for the rest.
  for (size_t j = 0; j < m; ++j) {
    if (!matched_[j]) continue;
    const Component& c = components[best_component_[j]];
    Tracker& t = trackers_[j];
    SupportKind kind = EdgeKind(c);
    const bool grew =
        c.box.width > t.clean_box().width + 1 || c.box.height > t.clean_box().height + 1;
    if (grew) {
      for (size_t k = 0; k < m; ++k) {
        // Only an established tracker (supported twice or more) counts: a one-frame noise
        // blob that vanished is not an object the component could have absorbed;
        const Tracker& other = trackers_[k];
        // and the component must have gained at least half of the other's area.
        if (k != j && !matched_[k] && other.supported_steps() >= 2 &&
            2 * (c.area - t.clean_area()) >= other.clean_area() &&
            other.last_box().Intersects(c.box, params_.delta)) {
          kind = SupportKind::kMerged;
          break;
        }
      }
    }
    t.Support(c, kind, step_);
  }
  for (size_t j = 0; j < m; ++j) {
    if (!matched_[j]) trackers_[j].Miss();
  }
  for (size_t i = 0; i < n; ++i) {
    const bool taken = best_tracker_[i] >= 0 && matched_[best_tracker_[i]] &&
                       best_component_[best_tracker_[i]] == static_cast<int>(i);
    if (taken) continue;
    const Component& c = components[i];
    trackers_.emplace_back(next_id_++, c, EdgeKind(c), step_, params_.tracker);
  }
  RetireLost();
}

void TrackerSet::RetireLost() {
  auto lost = [this](const Tracker& t) { return t.missed_steps() > params_.persistence; };
  if (params_.keep_retired) {
    for (Tracker& t : trackers_) {
      if (lost(t)) retired_.push_back(t);
    }
  }
  std::erase_if(trackers_, lost);
}

}  // namespace bootstrap::perception
