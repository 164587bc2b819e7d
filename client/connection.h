#pragma once

// Connection: the transport of one Client, internal to pong::client (Client and
// RequestChannel use it; no public header includes this one). A ZeroMQ DEALER socket to one
// endpoint with a receive timeout, request ids, and the Lazy Pirate rule: after a timeout the
// socket is replaced, so a late reply is never taken for the answer to a later request.
// Move-only; not thread-safe.

#include <cstdint>
#include <string>
#include <zmq.hpp>

#include "client/context.h"
#include "common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class Connection {
 public:
  // Connects (ZeroMQ connects lazily: nothing is sent yet), over CURVE when the two keys
  // (Z85) are set. kInvalidArgument for an endpoint ZeroMQ rejects or a bad key.
  static p2p::Result<Connection> Open(std::string endpoint, Context context, int timeout_ms,
                                      std::string server_public_key = {},
                                      std::string client_secret_key = {});

  // Assigns the next request id to `request`, serializes and queues it without waiting.
  p2p::Result<uint64_t> Send(pong::v1::Request& request);
  // Parses the next reply into `response`, waiting up to the timeout: kUnavailable naming the
  // endpoint when none comes (and the socket is replaced), kDataLoss when it does not parse.
  p2p::Status Receive(pong::v1::Response& response);
  // The next reply's bytes, unparsed, into `message`; kUnavailable as Receive.
  p2p::Status ReceiveMessage(zmq::message_t& message);
  // kDataLoss for a reply of `size` bytes that does not parse as a Response.
  p2p::Status NotAResponse(size_t size) const;
  // Receives until the reply to request `id` (skipping replies to earlier pipelined requests
  // nobody collected); an Error reply becomes its Status.
  p2p::Status Await(uint64_t id, pong::v1::Response& response);

  const std::string& endpoint() const { return endpoint_; }

 private:
  Connection(std::string endpoint, Context context, int timeout_ms, std::string server_public_key,
             std::string client_secret_key);
  p2p::Status OpenSocket();
  p2p::Status Unavailable() const;

  std::string endpoint_;
  int timeout_ms_;
  std::string server_public_key_;  // Z85; empty = plain
  std::string client_secret_key_;
  // This connection's ZeroMQ routing id, random and kept across the sockets that replace one
  // another after a timeout: a plain server knows a client by it (it owns the client's
  // worlds), so a reconnected client still reaches its worlds.
  std::string routing_id_;
  Context context_;  // declared before the socket: outlives it
  zmq::socket_t socket_;
  uint64_t next_request_id_ = 1;
  std::string out_buffer_;  // reused serialization buffer
};

}  // namespace pong::client
