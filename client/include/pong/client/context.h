#pragma once

// Context: the messaging context a client's sockets live in (ZeroMQ's I/O threads and the
// namespace of its inproc:// endpoints). A client and an in-process server that share one
// Context reach each other at an inproc:// endpoint: over a socket the server bound there, or,
// when the server offered itself at that endpoint (Offer), by direct calls with no socket at
// all (bootstrap-agent's embedded server). A client given no Context makes one of its own,
// which is all TCP and IPC endpoints need.
//
// A Context is a shared handle: copies refer to the same context, which ends with its last
// copy. Every Client, StreamSubscriber and embedded server keeps a copy, so the context always
// outlives their sockets and a Context may be dropped while they still run. Thread-safe.

#include <memory>
#include <string>

#include "pong/common/status.h"

namespace pong::client {

class InProcessService;

class Context {
 public:
  // A new context with one I/O thread (started with the first socket).
  Context();

  // Offers `service` to the clients of this context at `endpoint` (an inproc:// name): from
  // now on Client::Connect(endpoint) with this context calls it directly
  // (client/embedding/in_process_service.h) instead of opening a socket. The context holds the
  // service weakly: once it is destroyed its clients' calls fail with kUnavailable.
  // kFailedPrecondition when another live service is offered at that endpoint.
  p2p::Status Offer(const std::string& endpoint, std::weak_ptr<InProcessService> service) const;
  // Ends the offer at `endpoint`; clients connected before keep their service until it goes.
  void Withdraw(const std::string& endpoint) const;
  // The live service offered at `endpoint`, or null.
  std::shared_ptr<InProcessService> Offered(const std::string& endpoint) const;

  // The transport's own context, for in-process servers that bind on it: the type is defined
  // in client/embedding/zmq_context.h, the only header that exposes the transport.
  struct Native;
  Native& native() const { return *native_; }

 private:
  struct Offers;
  std::shared_ptr<Native> native_;
  std::shared_ptr<Offers> offers_;
};

}  // namespace pong::client
