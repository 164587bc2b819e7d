#pragma once

// TrackerSet: temporal association of components with trackers (paper section II.A).
//
// At each step every component is associated with an existing tracker if there is a clear best
// match within the threshold delta; otherwise it starts a new tracker. "Clear best match":
// the component and the tracker are each other's nearest (mutual nearest neighbours) among
// the candidates that pass two gates: the centroid is within delta px of the tracker's last
// position or of that position moved on by its velocity for the steps since (whichever is
// nearer; the first covers bounces, the second straight motion), and the areas differ by at
// most max_area_ratio (a component touching the frame border may be any smaller part of its
// object: only its growth is gated). A tracker without support survives `persistence` steps and
// reacquires support within the same threshold; after that it is retired.
//
// Each association is classified for the tracker's S/D bookkeeping (tracker.h): clipped when
// the component touches the frame border; merged when its bounding box grew by more than one
// pixel over the tracker's last clean box and its area over the last clean area by at least
// half the (clean) area of another live tracker, supported on two or more steps, that found no
// support this step within delta of it (two objects touching form one component; pixel noise
// stuck to a component is neither).

#include <cstdint>
#include <span>
#include <vector>

#include "agent/perception/components.h"
#include "agent/perception/tracker.h"

namespace bootstrap::perception {

class TrackerSet {
 public:
  struct Params {
    double delta = 12.0;          // association threshold, px (> 0)
    double max_area_ratio = 2.0;  // area gate (>= 1)
    int persistence = 2;          // steps a tracker survives without support (>= 0)
    int frame_width = 0;          // frame size, for the border test (> 0)
    int frame_height = 0;
    Tracker::Params tracker;
    // Keep retired trackers (the learning period reads them); off at run time.
    bool keep_retired = false;
  };

  explicit TrackerSet(const Params& params);

  // Drops every tracker (an episode boundary: objects jump). With keep_retired they move to
  // retired(). Tracker ids keep increasing over the set's life.
  void Clear();
  // One step: associates `components` (noise already removed) with the live trackers, updates
  // them and retires those lost for more than `persistence` steps. Allocates only when the
  // number of trackers exceeds any previous step's.
  void Update(std::span<const Component> components);

  // Live trackers in order of creation (including those coasting without support).
  const std::vector<Tracker>& trackers() const { return trackers_; }
  // The live tracker with id `id`, or nullptr; the mutable one is for a perceiver that locates
  // objects itself (Tracker::Locate).
  Tracker* Find(int id);
  const Tracker* Find(int id) const;
  // Retired trackers in order of retirement (keep_retired only).
  const std::vector<Tracker>& retired() const { return retired_; }
  // Steps (Update calls) so far.
  int64_t steps() const { return step_; }

 private:
  double Distance(const Component& c, const Tracker& t) const;
  // kClipped when `c` touches the frame border (part of its object may be outside), else kClean.
  SupportKind EdgeKind(const Component& c) const;
  void RetireLost();

  Params params_;
  std::vector<Tracker> trackers_;
  std::vector<Tracker> retired_;
  int next_id_ = 0;
  int64_t step_ = 0;
  // Scratch, reused across steps.
  std::vector<int> best_tracker_;    // per component
  std::vector<int> best_component_;  // per tracker
  std::vector<double> best_distance_;
  std::vector<uint8_t> matched_;  // per tracker
};

}  // namespace bootstrap::perception
