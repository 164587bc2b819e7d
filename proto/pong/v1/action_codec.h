#pragma once

// The one conversion between the domain's p2p::Action (pong/common/action.h) and the wire's
// pong.v1.Action, used by the client (requests) and the server (requests, specs and streamed
// frames). On the wire an action is its index + 1: 0 is ACTION_UNSPECIFIED, which a server
// rejects as a client bug.

#include "pong/common/action.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::v1 {

// The wire value of `action`.
constexpr Action ActionToProto(p2p::Action action) {
  return static_cast<Action>(p2p::ActionIndex(action) + 1);
}

// The action a wire value names; kInvalidArgument naming the value and the valid ones for
// ACTION_UNSPECIFIED and values out of range (an int: a request may carry any).
p2p::Result<p2p::Action> ActionFromProto(int wire_action);

}  // namespace pong::v1
