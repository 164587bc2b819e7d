#pragma once

// WirePeer: a raw pong.v1 DEALER connection (client/conformance/wire_connection.h) with a
// ZeroMQ context of its own, for the networked tests that send what no client would: bytes
// that do not parse, requests with ids of their own, pipelines that are never read, a reused
// routing id. Link pong::conformance.

#include <string>
#include <utility>

#include <zmq.hpp>

#include "client/conformance/wire_connection.h"

namespace pong::testing {

namespace detail {
// Built before the connection that borrows it (a base class is built before the next one).
struct OwnContext {
  zmq::context_t context{1};
};
}  // namespace detail

class WirePeer : private detail::OwnContext, public conformance::WireConnection {
 public:
  // Connects to `endpoint`; every receive waits at most `timeout_ms`. A non-empty
  // `routing_id` names the connection (and each socket that replaces it after a timeout).
  explicit WirePeer(const std::string& endpoint, int timeout_ms = 5000, std::string routing_id = {})
      : WireConnection(context, endpoint, zmq::socket_type::dealer, timeout_ms, {},
                       std::move(routing_id)) {}
  WirePeer(const WirePeer&) = delete;
  WirePeer& operator=(const WirePeer&) = delete;
  WirePeer(WirePeer&&) = delete;
  WirePeer& operator=(WirePeer&&) = delete;
};

}  // namespace pong::testing
