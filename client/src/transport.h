#pragma once

// Transport: how one Connection's requests reach its server and the replies come back,
// internal to pong::client. ZmqTransport (client/src/zmq_transport.h) sends serialized requests
// over a DEALER socket (tcp://, ipc://, inproc://) and receives serialized replies;
// InProcessTransport (client/src/in_process_transport.h) calls a server of this process directly
// and receives the Response message itself, with no socket and no copy of the reply.
// Not thread-safe, like the Connection that owns it.

#include <string_view>

#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

// One reply as a transport delivers it: either its serialized bytes or the Response message,
// whose contents the receiver may take (swap out). Valid until the transport's next Receive.
struct ReplyView {
  std::string_view bytes;                 // when `message` is null
  pong::v1::Response* message = nullptr;  // when set, `bytes` is empty
};

class Transport {
 public:
  virtual ~Transport() = default;

  // Sends `request` (its request_id already assigned) without waiting for the reply.
  // kUnavailable naming the endpoint when it cannot be sent.
  virtual p2p::Status Send(const pong::v1::Request& request) = 0;
  // The next reply in the order of the requests, waiting up to the transport's timeout:
  // kUnavailable naming the endpoint when none comes.
  virtual p2p::Status Receive(ReplyView& reply) = 0;
};

}  // namespace pong::client
