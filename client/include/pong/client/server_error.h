#pragma once

// A server's Error reply as a Status, the form every client call reports it in.

#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

// The code mapped by pong/v1/error_codes.h (kInvalidArgument for a version mismatch, kNotFound
// for an unknown world, ...); the message "server error <ERROR_CODE_NAME>: <the server's
// message>", the code's number standing in for a name this client does not know.
p2p::Status StatusFromError(const pong::v1::Error& error);

}  // namespace pong::client
