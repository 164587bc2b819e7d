#pragma once

// Object discovery: from the trackers of the learning period to the persistent objects, their
// names and the surface variables (paper section II.A, Table I).
//
// Trackers with at least min_tracker_observations clean observations are grouped, longest
// first, into objects: a tracker joins the object it matches best on the percepts static in
// both (IdentityDistance on their mean values), otherwise it starts an object. An object's D
// is the union of its trackers' D and S = P - D. Objects whose trackers were supported in at
// least min_presence of the tracking frames are persistent; the others (noise, transients)
// are dropped. Objects are told apart by their static percepts only: two objects whose
// static percepts agree within tolerance are one object to the agent, unless count_instances
// is on: then an object whose trackers were supported on n times as many frames as there were
// (presence rounded to n >= 2) is n objects alike, seen at once (two pucks).
//
// Names, derived from the percepts only: an object whose x is static is "l" or "r" by the
// half of the frame its x lies in; an object whose x and y are both dynamic is "p"; any other
// is "o". Repeats get a numeric suffix from the second on ("p", "p2"). Order: static-x
// objects left to right, then the x-and-y movers, then the others (each by decreasing area,
// then decreasing perimeter).
//
// Surface variables: the dynamic percepts of the persistent objects, named
// "<percept>_<object>", in object order and within an object in percept order (x, y, area,
// perimeter). On the default world: y_l, y_r, x_p, y_p.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "agent/perception/object_model.h"
#include "agent/perception/tracker.h"

namespace bootstrap::perception {

struct DiscoveryParams {
  int min_tracker_observations = 10;  // see PerceptionConfig
  double min_presence = 0.5;
  IdentityTolerance identity{12.0, 0.25};  // position_tolerance px, shape_tolerance
  // See PerceptionConfig::count_instances.
  bool count_instances = false;
};

// The persistent objects among `trackers` (every tracker of the tracking period, live or
// retired), named and in the stable order above. `tracking_frames` > 0 frames were observed;
// `frame_width` decides left from right.
std::vector<ObjectModel> DiscoverObjects(std::span<const Tracker> trackers, int64_t tracking_frames,
                                         int frame_width, const DiscoveryParams& params);

// One surface variable: a dynamic percept of a persistent object.
struct SurfaceVariable {
  std::string name;   // "<percept>_<object>", e.g. "y_l"
  size_t object = 0;  // index into the objects
  Percept percept = Percept::kX;
};

// The surface variables of `objects` (in their order), as described above.
std::vector<SurfaceVariable> SurfaceVariablesOf(std::span<const ObjectModel> objects);

}  // namespace bootstrap::perception
