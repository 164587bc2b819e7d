#pragma once

// Tracker: one hypothesis that successive components are the same object (paper section
// II.A). It keeps the object's current percepts and splits them into static percepts S and
// dynamic percepts D by the paper's formula S = intersection over t of (P - Delta_t),
// D = union over t of Delta_t, where Delta_t is the set of percepts that change at step t.
//
// Robust change detection, so that what is not the object's own motion never makes a
// percept dynamic:
// - only *clean* observations count: a component that touches the frame border (clipped) or
//   that absorbed another tracked object (merged, e.g. the puck touching a paddle) says nothing
//   about the object's shape or position;
// - a percept is in Delta_t when it has been beyond its tolerance (position_tolerance px for
//   x and y, shape_tolerance x value for area and perimeter) of its last confirmed value on
//   change_confirmation consecutive clean observations; the confirmed value then moves to the
//   new one. Pixel noise lasts one frame, so it never confirms a change;
// - the first confirmed value is the per-percept median of the first change_confirmation
//   clean observations (no change is detected before), so a noisy or merged first frame does
//   not become the reference.
// TrackerSet (tracker_set.h) decides which component supports which tracker.

#include <cstdint>

#include "agent/perception/components.h"
#include "agent/perception/percept.h"

namespace bootstrap::perception {

// The percepts of a component as a value array (x, y, area, perimeter).
PerceptValues PerceptsOf(const Component& c);

// How a supporting component relates to the object it supports.
enum class SupportKind : uint8_t {
  kClean,    // the component is the object alone, wholly inside the frame
  kClipped,  // the component touches the frame border: position yes, shape no
  kMerged,   // the component also holds another tracked object: neither
};

class Tracker {
 public:
  // Change-detection parameters (see the file comment; PerceptionConfig has the defaults).
  struct Params {
    double position_tolerance = 0.5;
    double shape_tolerance = 0.25;
    int change_confirmation = 3;  // 1..kMaxConfirmation
  };
  static constexpr int kMaxConfirmation = 8;

  // A new tracker for `first`, created at step `step` (a running frame counter).
  Tracker(int id, const Component& first, SupportKind support, int64_t step, const Params& params);

  // `c` supports the tracker at step `step`.
  void Support(const Component& c, SupportKind support, int64_t step);
  // No component supported the tracker at this step.
  void Miss();
  // The object was found at `box` inside a merged component (contact_split.h): x and y become
  // the box's centre, which is also the last position for association, and the tracker counts
  // as supported by a merged component at this step (missed_steps() 0). Shape percepts, velocity, S
  // and D are not touched: a merged component says nothing about them.
  void Locate(const BoundingBox& box);

  int id() const { return id_; }
  // Consecutive steps without support (0 when supported at the last step).
  int missed_steps() const { return missed_; }
  // Steps with support (any kind) and clean observations over the tracker's life.
  int supported_steps() const { return supported_; }
  int clean_observations() const { return clean_; }
  // Kind of the last support (meaningful when missed_steps() == 0).
  SupportKind last_support() const { return last_support_; }

  // Current percepts: x and y from the last clean or clipped support, area and perimeter
  // from the last clean one (the first support's before any clean one).
  const PerceptValues& values() const { return values_; }
  // Mean of each percept over the clean observations (the first support's values before).
  PerceptValues MeanValues() const;

  // Centroid of the last supporting component and the displacement per step between the last
  // two clean observations (0 before two), for association.
  double last_x() const { return last_x_; }
  // Area of the last supporting component (the reference of the association's area gate).
  int last_area() const { return last_area_; }
  double last_y() const { return last_y_; }
  double velocity_x() const { return vx_; }
  double velocity_y() const { return vy_; }
  // Bounding boxes of the last supporting component and of the last clean one.
  const BoundingBox& last_box() const { return last_box_; }
  const BoundingBox& clean_box() const { return clean_box_; }
  // Area of the last clean observation (of the first support before any).
  int clean_area() const { return static_cast<int>(values_[static_cast<size_t>(Percept::kArea)]); }

  // D: percepts that have changed so far; S = P - D.
  PerceptSet dynamic_percepts() const { return dynamic_; }
  PerceptSet static_percepts() const { return dynamic_.Complement(); }

 private:
  void ObserveClean(const Component& c, int64_t step);

  int id_;
  Params params_;
  int missed_ = 0;
  int supported_ = 0;
  int clean_ = 0;
  SupportKind last_support_;
  PerceptValues values_{};
  PerceptValues sums_{};
  double last_x_ = 0;
  int last_area_ = 0;
  double last_y_ = 0;
  double vx_ = 0;
  double vy_ = 0;
  int64_t last_clean_step_ = -1;
  BoundingBox last_box_;
  BoundingBox clean_box_;
  // Change detection: the confirmed value of each percept and how many consecutive clean
  // observations have been beyond tolerance of it.
  PerceptValues confirmed_{};
  std::array<PerceptValues, kMaxConfirmation> warmup_{};  // the first clean observations
  std::array<int, kNumPercepts> pending_{};
  PerceptSet dynamic_;
};

}  // namespace bootstrap::perception
