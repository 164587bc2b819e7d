#pragma once

// WireConnection: a raw pong.v1 request connection (ZeroMQ DEALER or REQ) for the
// conformance suite. It deliberately shares no code with the C++ client (pong/client/client.h):
// the suite checks what a server does on the wire, including bytes no client would send.

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include <zmq.hpp>

#include "pong/v1/pong.pb.h"

namespace pong::conformance {

// CURVE client keys (Z85) for the suite's sockets; all empty = plain connections.
struct CurveClientKeys {
  std::string server_public_key;
  std::string client_public_key;
  std::string client_secret_key;
  // Makes `socket` a CURVE client with these keys (nothing when they are empty).
  void Apply(zmq::socket_t& socket) const;
};

class WireConnection {
 public:
  // Connects a socket of `type` (zmq::socket_type::dealer or ::req) to `endpoint` on
  // `context` (borrowed; must outlive the connection). Every receive waits at most
  // `timeout_ms`. Over CURVE when `keys` are set. A non-empty `routing_id` (1 to 255 bytes,
  // not starting with a zero byte) names the connection to the server, and every socket that
  // replaces it after a timeout; empty lets ZeroMQ pick one.
  WireConnection(zmq::context_t& context, std::string endpoint, zmq::socket_type type,
                 int timeout_ms, CurveClientKeys keys = {}, std::string routing_id = {});
  WireConnection(WireConnection&&) = default;
  WireConnection& operator=(WireConnection&&) = default;

  // Sends `bytes` as one message (a REQ socket adds its empty delimiter frame itself).
  void SendBytes(std::string_view bytes);
  // Sends `frames` as the parts of one message (more than one: a request no server can take
  // as one serialized Request).
  void SendFrames(std::initializer_list<std::string_view> frames);
  // Assigns `request` the next request id, serializes and sends it; returns the id.
  uint64_t Send(pong::v1::Request& request);
  // The next reply, or nullopt when none arrives within the timeout (the socket is then
  // replaced, so a late reply cannot be taken for a later one) or it does not parse.
  std::optional<pong::v1::Response> Receive();
  // Send + Receive.
  std::optional<pong::v1::Response> Call(pong::v1::Request& request);

  const std::string& endpoint() const { return endpoint_; }

 private:
  void Open();

  zmq::context_t* context_;
  std::string endpoint_;
  zmq::socket_type type_;
  int timeout_ms_;
  CurveClientKeys keys_;
  std::string routing_id_;
  uint64_t next_id_ = 1;
  zmq::socket_t socket_;
};

}  // namespace pong::conformance
