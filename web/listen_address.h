#pragma once

// The address pong-web listens on (--listen HOST:PORT), and whether it is loopback: pong-web
// serves loopback by default and any other address only with TLS and an access token, or
// with --insecure, as pong-server serves plain connections (docs/WEB.md, "Safety").

#include <cstdint>
#include <string>
#include <string_view>

#include "pong/common/status.h"

namespace pong::web {

struct ListenAddress {
  std::string host;   // an IPv4 or IPv6 address (IPv6 without brackets), or "localhost"
  uint16_t port = 0;  // 0 = a free port, chosen when binding
  bool loopback = false;
};

// Parses "HOST:PORT" or "[IPV6]:PORT". kInvalidArgument naming the fault: no port, a port
// outside [0, 65535], a host that is not an IP address or "localhost".
p2p::Result<ListenAddress> ParseListenAddress(std::string_view text);

}  // namespace pong::web
