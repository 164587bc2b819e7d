#pragma once

// The endpoints a server binds. IsLocalEndpoint: whether one is reachable from this machine
// only: tcp:// on a loopback address (127.0.0.0/8, ::1, an IPv4-mapped 127.x address, or the
// name localhost), ipc:// and inproc://. pong-server serves plain (unauthenticated,
// unencrypted) connections on such endpoints only, unless the operator passes --insecure.
// Bind: binds a socket to one the way a user writes it (docs/protocol.md, "The pong-server
// command line").

#include <string>
#include <string_view>

namespace zmq {
class socket_t;
}

namespace pong::server {

bool IsLocalEndpoint(std::string_view endpoint);

// Binds `socket` to `endpoint`. ZeroMQ binds numeric addresses, `*` and interface names, not
// host names, and IPv6 addresses only with ZMQ_IPV6: so tcp://localhost:PORT binds
// 127.0.0.1:PORT (where a ZeroMQ client's tcp://localhost connects, ZeroMQ resolving names to
// IPv4 unless the client enables IPv6), and an IPv6 address (tcp://[::1]:PORT) turns ZMQ_IPV6
// on first. Throws zmq::error_t as socket_t::bind does.
void Bind(zmq::socket_t& socket, const std::string& endpoint);

}  // namespace pong::server
