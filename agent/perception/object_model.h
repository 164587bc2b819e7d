#pragma once

// ObjectModel: one object the agent has individuated (a row of the paper's Table I): its name,
// its static percepts with their values and its dynamic percepts. Static percepts re-identify
// the object whenever a new tracker appears (a new episode, or a tracker lost for too long),
// so the same physical object keeps the same identity over a whole run.

#include <optional>
#include <string>

#include "agent/perception/percept.h"

namespace bootstrap::perception {

struct ObjectModel {
  // Readable name derived from the percepts (object_discovery.h): "l", "r", "p", "o", with a
  // numeric suffix for repeats ("p2").
  std::string name;
  // S and D of the object: D is the union of its trackers' D, S = P - D.
  PerceptSet static_percepts;
  PerceptSet dynamic_percepts;
  // Mean value of each static percept over the learning period (entries of dynamic percepts
  // hold the learning-period mean too, for reports only).
  PerceptValues values{};
  // Fraction of the tracking-period frames in which one of its trackers had support.
  double presence = 0;
};

// Tolerances of the identity test (PerceptionConfig has the defaults).
struct IdentityTolerance {
  double position = 12.0;  // px, for static x and y
  double shape = 0.5;      // fraction, for static area and perimeter
};

// The identity distance of an observation `values` to `object`: the largest of its static
// percepts' differences, each divided by its tolerance. nullopt when some static percept is
// out of tolerance (the observation is not this object) or the object has no static percept.
std::optional<double> IdentityDistance(const ObjectModel& object, const PerceptValues& values,
                                       const IdentityTolerance& tolerance);

}  // namespace bootstrap::perception
