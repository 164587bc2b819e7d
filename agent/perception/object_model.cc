#include "agent/perception/object_model.h"

#include <algorithm>
#include <cmath>

namespace bootstrap::perception {

std::optional<double> IdentityDistance(const ObjectModel& object, const PerceptValues& values,
                                       const IdentityTolerance& tolerance) {
  if (object.static_percepts.empty()) return std::nullopt;
  double worst = 0;
  for (Percept p : kAllPercepts) {
    if (!object.static_percepts.Contains(p)) continue;
    const auto i = static_cast<size_t>(p);
    const bool position = p == Percept::kX || p == Percept::kY;
    const double scale =
        position ? tolerance.position : tolerance.shape * std::max(std::abs(object.values[i]), 1.0);
    const double d = std::abs(values[i] - object.values[i]) / scale;
    if (d > 1.0) return std::nullopt;
    worst = std::max(worst, d);
  }
  return worst;
}

}  // namespace bootstrap::perception
