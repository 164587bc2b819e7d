#include "agent/perception/perception_config.h"

#include <string>

#include "agent/perception/tracker.h"

namespace bootstrap::perception {

p2p::Status PerceptionConfig::Validate() const {
  auto bad = [](const std::string& field, const std::string& range) {
    return p2p::InvalidArgument("PerceptionConfig." + field + " must be " + range);
  };
  if (background_steps < 1) return bad("background_steps", ">= 1");
  if (tracking_steps < 1) return bad("tracking_steps", ">= 1");
  if (!(hold_min_fraction > 0 && hold_min_fraction <= hold_max_fraction &&
        hold_max_fraction <= 4)) {
    return bad("hold_min_fraction/hold_max_fraction", "0 < min <= max <= 4");
  }
  if (background_max_off_run < 1) return bad("background_max_off_run", ">= 1");
  if (connectivity != Connectivity::kFour && connectivity != Connectivity::kEight) {
    return bad("connectivity", "kFour or kEight");
  }
  if (min_component_area < 1) return bad("min_component_area", ">= 1");
  if (!(delta > 0)) return bad("delta", "> 0");
  if (!(max_area_ratio >= 1)) return bad("max_area_ratio", ">= 1");
  if (persistence < 0) return bad("persistence", ">= 0");
  if (!(position_tolerance > 0)) return bad("position_tolerance", "> 0");
  if (!(shape_tolerance > 0)) return bad("shape_tolerance", "> 0");
  if (change_confirmation < 1 || change_confirmation > Tracker::kMaxConfirmation) {
    return bad("change_confirmation", "in [1, 8]");
  }
  if (min_tracker_observations < 1) return bad("min_tracker_observations", ">= 1");
  if (!(min_presence > 0 && min_presence <= 1)) return bad("min_presence", "in (0, 1]");
  if (!(identity_position_tolerance > 0)) return bad("identity_position_tolerance", "> 0");
  if (!(identity_shape_tolerance > 0)) return bad("identity_shape_tolerance", "> 0");
  return p2p::Status::Ok();
}

}  // namespace bootstrap::perception
