#include "agent/perception/babbler.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "pong/common/check.h"

namespace bootstrap::perception {
namespace {

constexpr std::array<Action, 2> kBackground = {Action::kUp, Action::kDown};
constexpr std::array<Action, 3> kTracking = {Action::kUp, Action::kDown, Action::kSteady};

}  // namespace

std::span<const Action> Babbler::BackgroundActions() { return kBackground; }
std::span<const Action> Babbler::TrackingActions() { return kTracking; }

Babbler::Babbler(int frame_height, double hold_min_fraction, double hold_max_fraction) {
  P2P_CHECK(frame_height > 0 && hold_min_fraction > 0 && hold_min_fraction <= hold_max_fraction);
  min_hold_ = std::max(1, static_cast<int>(std::lround(hold_min_fraction * frame_height)));
  max_hold_ = std::max(min_hold_, static_cast<int>(std::lround(hold_max_fraction * frame_height)));
}

Action Babbler::Next(std::span<const Action> actions, p2p::Rng& rng) {
  P2P_CHECK(!actions.empty());
  if (remaining_ <= 0) {
    current_ = actions[rng.UniformInt(actions.size())];
    remaining_ = min_hold_ +
                 static_cast<int>(rng.UniformInt(static_cast<uint64_t>(max_hold_ - min_hold_) + 1));
  }
  --remaining_;
  return current_;
}

}  // namespace bootstrap::perception
