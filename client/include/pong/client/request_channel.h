#pragma once

// RequestChannel: raw pong.v1 requests and replies over a Client's connection, for tools and
// tests that build their own messages (pipelining, conformance, replay, step-rate tools). The
// agent and ordinary callers use Client's typed calls instead.

#include <cstdint>

#include "pong/client/client.h"
#include "pong/client/server_error.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class RequestChannel {
 public:
  // Borrows `client`, which must outlive the channel. Requests made through the channel and
  // through the client share one connection and one sequence of request ids. Not thread-safe.
  explicit RequestChannel(Client& client);

  // Sends `request` without waiting; its request_id is assigned here and returned. Several
  // requests may be sent before their replies are received (pipelining): replies come in order.
  p2p::Result<uint64_t> Send(pong::v1::Request& request);
  // The next reply, error replies included, waiting up to the client's timeout (kUnavailable
  // naming the endpoint after it).
  p2p::Result<pong::v1::Response> Receive();
  // Send, then wait for the reply carrying its id (skipping replies to earlier requests not
  // yet received); an Error reply becomes its Status (pong/client/server_error.h).
  p2p::Result<pong::v1::Response> Call(pong::v1::Request& request);

 private:
  Connection* connection_;
};

}  // namespace pong::client
