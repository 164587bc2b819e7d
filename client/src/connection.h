#pragma once

// Connection: one Client's connection to its server, internal to pong::client (Client and
// RequestChannel use it; no public header includes this one). It assigns request ids and
// matches replies to them over a Transport (client/src/transport.h): a ZeroMQ socket, or direct
// calls into a server of this process that offered itself at the endpoint in the client's
// Context. Move-only; not thread-safe.

#include <cstdint>
#include <memory>
#include <string>

#include "client/src/transport.h"
#include "pong/client/client.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class Connection {
 public:
  // Connects to `endpoint` with `options` (context, timeout, CURVE keys): in process when a
  // server is offered at `endpoint` in the context and no CURVE keys are set, over a ZeroMQ
  // socket otherwise (which connects lazily: nothing is sent yet). kInvalidArgument for an
  // endpoint ZeroMQ rejects or a bad key.
  static p2p::Result<Connection> Open(std::string endpoint, const ClientOptions& options);

  // Assigns the next request id to `request` and sends it without waiting.
  p2p::Result<uint64_t> Send(pong::v1::Request& request);
  // The next reply into `response` (swapped in: `response`'s old contents go back to the
  // transport for a later reply to reuse), waiting up to the timeout: kUnavailable naming the
  // endpoint when none comes, kDataLoss when it does not parse.
  p2p::Status Receive(pong::v1::Response& response);
  // The next reply where the transport keeps it (valid until the next receive; its contents
  // may be taken); errors as Receive.
  p2p::Status ReceiveReply(pong::v1::Response*& reply);
  // Receives until the reply to request `id` (skipping replies to earlier pipelined requests
  // nobody collected); an Error reply becomes its Status.
  p2p::Status Await(uint64_t id, pong::v1::Response& response);

  const std::string& endpoint() const { return endpoint_; }

 private:
  Connection(std::string endpoint, std::unique_ptr<Transport> transport);

  std::string endpoint_;
  std::unique_ptr<Transport> transport_;
  uint64_t next_request_id_ = 1;
};

}  // namespace pong::client
