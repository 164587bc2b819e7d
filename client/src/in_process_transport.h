#pragma once

// InProcessTransport: a Connection's transport to a server of this process that offered itself
// in the client's Context (client/embedding/in_process_service.h), internal to pong::client. Send
// hands the Request message to the service on the calling thread, which answers at once into a
// Response message kept here; Receive hands that message over. No socket, no thread hop, no
// serialization of the request or the reply, no copy of the reply: a frame is copied only where
// the server encodes it.
//
// Replies not yet received stay queued here in request order (pipelining works as over a
// socket); the service refuses requests beyond its pipelining limits as the socket server
// does. Each transport is one connection, hence one caller owning its worlds. A send once the
// service is gone, or a receive with no reply queued, is kUnavailable at once: nothing could
// answer later. Replies answered before the service went are still received.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/embedding/in_process_service.h"
#include "client/src/transport.h"
#include "pong/common/status.h"

namespace pong::client {

class InProcessTransport final : public Transport {
 public:
  // A connection to `service`, offered at `endpoint` (for messages). The service is held
  // weakly, so a server stopped while its clients remain is not kept alive by them.
  InProcessTransport(std::string endpoint, std::weak_ptr<InProcessService> service);

  p2p::Status Send(const pong::v1::Request& request) override;
  p2p::Status Receive(pong::v1::Response*& reply) override;

 private:
  struct Queued {
    std::unique_ptr<pong::v1::Response> response;
    // Its serialized size, counted against the server's max_queued_bytes; nullopt until a
    // request is sent while it waits (a caller that reads each reply before its next request,
    // as lock-step and batch callers do, never has it computed).
    std::optional<uint64_t> bytes;
  };
  p2p::Status Gone() const;

  std::string endpoint_;
  std::weak_ptr<InProcessService> service_;
  std::string name_;           // this connection, unique in the process: the server's caller
  std::deque<Queued> queued_;  // replies not yet received, oldest first
  uint64_t queued_bytes_ = 0;  // the sum of their known sizes
  std::unique_ptr<pong::v1::Response> received_;  // the reply the latest Receive handed over
  // Responses received and done with, reused (with their buffers) for later replies.
  std::vector<std::unique_ptr<pong::v1::Response>> spare_;
};

}  // namespace pong::client
