#pragma once

// CURVE client settings of a ZeroMQ socket, internal to pong::client (Connection and
// StreamSubscriber use it). See ClientOptions::server_public_key.

#include <string>
#include <zmq.hpp>

#include "pong/common/status.h"

namespace pong::client {

// Checks a CURVE key pair setting: both keys empty (plain) or both Z85 keys. kInvalidArgument
// saying which is wrong otherwise.
p2p::Status CheckCurveKeys(const std::string& server_public_key,
                           const std::string& client_secret_key);

// Makes `socket` a CURVE client of the server with `server_public_key`, as the holder of
// `client_secret_key` (both Z85, checked by CheckCurveKeys). Nothing to do when both are empty.
void ApplyCurveKeys(zmq::socket_t& socket, const std::string& server_public_key,
                    const std::string& client_secret_key);

}  // namespace pong::client
