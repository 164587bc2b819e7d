#pragma once

// The client's Action is the one motor signal of Pong (pong/common/action.h); on the wire it
// becomes a pong.v1.Action (pong/v1/action_codec.h).

#include "pong/common/action.h"

namespace pong::client {

using p2p::Action;
using p2p::kNumActions;

}  // namespace pong::client
