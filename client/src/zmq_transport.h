#pragma once

// ZmqTransport: a Connection's transport over a ZeroMQ DEALER socket to one endpoint (tcp://,
// ipc://, or inproc:// in the Context a server bound it in), internal to pong::client. Each
// receive waits up to the timeout; after a timeout the socket is replaced (the Lazy Pirate
// rule) under the same routing id, so the server still knows the client and a late reply is
// skipped by its request id (Connection::Await).

#include <chrono>
#include <memory>
#include <string>
#include <zmq.hpp>

#include "client/src/response_parser.h"
#include "client/src/transport.h"
#include "pong/client/context.h"
#include "pong/common/status.h"

namespace pong::client {

class ZmqTransport final : public Transport {
 public:
  // Connects (ZeroMQ connects lazily: nothing is sent yet), over CURVE when the two keys
  // (Z85, checked by CheckCurveKeys) are set; each receive spins `busy_poll_us` microseconds
  // (0: none) before it blocks. kInvalidArgument for an endpoint ZeroMQ rejects.
  static p2p::Result<std::unique_ptr<ZmqTransport>> Open(std::string endpoint, Context context,
                                                         int timeout_ms, int busy_poll_us,
                                                         std::string server_public_key,
                                                         std::string client_secret_key);

  p2p::Status Send(const pong::v1::Request& request) override;
  p2p::Status Receive(pong::v1::Response*& reply) override;

 private:
  ZmqTransport(std::string endpoint, Context context, int timeout_ms, int busy_poll_us,
               std::string server_public_key, std::string client_secret_key);
  // The next reply into reply_, spinning first when busy-polling; false after the timeout.
  bool ReceiveMessage();
  p2p::Status OpenSocket();
  p2p::Status Unavailable() const;

  std::string endpoint_;
  int timeout_ms_;
  std::chrono::microseconds busy_poll_;
  std::string server_public_key_;  // Z85; empty = plain
  std::string client_secret_key_;
  // This connection's ZeroMQ routing id, random and kept across the sockets that replace one
  // another after a timeout: a plain server knows a client by it (it owns the client's
  // worlds), so a reconnected client still reaches its worlds.
  std::string routing_id_;
  Context context_;  // declared before the socket: outlives it
  zmq::socket_t socket_;
  std::string out_buffer_;  // reused serialization buffer
  zmq::message_t reply_;    // the latest reply's bytes
  ResponseParser parser_;
  pong::v1::Response response_;  // the latest reply, read from reply_
};

}  // namespace pong::client
