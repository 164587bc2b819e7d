#pragma once

// The one mapping between the wire's pong.v1.ErrorCode and the domain's p2p::StatusCode, used
// by the server (a failed Status becomes an Error reply) and by the client (an Error reply
// becomes a Status).
//
// Every wire code has a status code. Several wire codes share one status code (a version
// mismatch is an invalid argument, a missing capability a failed precondition, an oversized
// message an exhausted resource); the status code maps back to its canonical wire code, the
// first of those. kUnavailable (nothing answered) and kOk are never sent on the wire: they map
// to ERROR_CODE_INTERNAL and ERROR_CODE_UNSPECIFIED.

#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::v1 {

// The status code a client reports for a wire error. ERROR_CODE_UNSPECIFIED and values this
// version does not know (a newer server) are kInternal.
p2p::StatusCode StatusCodeFromErrorCode(ErrorCode code);

// The wire error a server sends for a failed status code.
ErrorCode ErrorCodeFromStatusCode(p2p::StatusCode code);

}  // namespace pong::v1
