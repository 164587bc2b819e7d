#pragma once

// Whether a ZeroMQ endpoint a server binds is reachable from this machine only: tcp:// on a
// loopback address (127.0.0.0/8, ::1, an IPv4-mapped 127.x address, or the name localhost),
// ipc:// and inproc://. pong-server serves plain (unauthenticated, unencrypted) connections
// on such endpoints only, unless the operator passes --insecure.

#include <string_view>

namespace pong::server {

bool IsLocalEndpoint(std::string_view endpoint);

}  // namespace pong::server
