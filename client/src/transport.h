#pragma once

// Transport: how one Connection's requests reach its server and the replies come back,
// internal to pong::client. ZmqTransport (client/src/zmq_transport.h) sends serialized requests
// over a DEALER socket (tcp://, ipc://, inproc://) and reads the serialized replies into a kept
// Response (client/src/response_parser.h); InProcessTransport (client/src/in_process_transport.h)
// calls a server of this process directly with the Request message and receives the Response
// message itself, with no socket, no serialization and no copy of the reply. Either way a reply
// arrives in one shape, a Response message. Not thread-safe, like the Connection that owns it.

#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class Transport {
 public:
  virtual ~Transport() = default;

  // Sends `request` (its request_id already assigned) without waiting for the reply.
  // kUnavailable naming the endpoint when it cannot be sent.
  virtual p2p::Status Send(const pong::v1::Request& request) = 0;
  // The next reply in the order of the requests, waiting up to the transport's timeout:
  // kUnavailable naming the endpoint when none comes, kDataLoss when what came is not a
  // Response. `reply` points to a message the transport keeps, whose contents the receiver may
  // take (swap out); valid until the next Receive.
  virtual p2p::Status Receive(pong::v1::Response*& reply) = 0;
};

}  // namespace pong::client
