#pragma once

// InProcessService: a pong.v1 server in this process that its clients call directly, with no
// socket, no thread hop and no copy of the reply (as gRPC's in-process channel). A server
// offers one in a Context under an inproc:// endpoint (Context::Offer); Client::Connect to that
// endpoint with that Context then hands each Request message to Handle on the calling thread
// and takes the Response message it fills (client/src/in_process_transport.h): nothing is
// serialized either way.
// embedded/embedded_server.h implements it over the server's own protocol code, so the replies,
// errors and limits are those of the socket path.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "pong/v1/pong.pb.h"

namespace pong::client {

class InProcessService {
 public:
  virtual ~InProcessService() = default;

  // Answers the pong.v1.Request `request` into `response` (overwritten; a reused message keeps
  // its buffers) on the calling thread, as the socket server answers the same request
  // serialized. `connection` names the client connection, unique in this process: the
  // server's caller, which owns the worlds it creates. `queued_replies` and `queued_bytes`: the
  // replies this connection has not read yet (and their serialized size), for the server's
  // pipelining limits. Thread-safe: every client thread of the process calls it; never throws.
  virtual void Handle(const pong::v1::Request& request, std::string_view connection,
                      size_t queued_replies, uint64_t queued_bytes,
                      pong::v1::Response& response) = 0;
};

}  // namespace pong::client
