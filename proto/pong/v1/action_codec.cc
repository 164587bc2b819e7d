#include "pong/v1/action_codec.h"

#include <string>

namespace pong::v1 {

static_assert(ActionToProto(p2p::Action::kUp) == ACTION_UP);
static_assert(ActionToProto(p2p::Action::kDown) == ACTION_DOWN);
static_assert(ActionToProto(p2p::Action::kSteady) == ACTION_STEADY);
static_assert(ACTION_STEADY - ACTION_UP + 1 == p2p::kNumActions);

p2p::Result<p2p::Action> ActionFromProto(int wire_action) {
  if (wire_action >= ACTION_UP && wire_action <= ACTION_STEADY) {
    return p2p::ActionFromIndex(wire_action - ACTION_UP);
  }
  return p2p::InvalidArgument("action " + std::to_string(wire_action) +
                              " is out of range; use ACTION_UP (1), ACTION_DOWN (2) or "
                              "ACTION_STEADY (3)");
}

}  // namespace pong::v1
