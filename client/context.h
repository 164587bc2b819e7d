#pragma once

// Context: the messaging context a client's sockets live in (ZeroMQ's I/O threads and the
// namespace of its inproc:// endpoints). A client and an in-process server that share one
// Context reach each other over inproc:// (bootstrap-agent's embedded server); a client given
// no Context makes one of its own, which is all TCP and IPC endpoints need.
//
// A Context is a shared handle: copies refer to the same context, which ends with its last
// copy. Every Client, StreamSubscriber and embedded server keeps a copy, so the context always
// outlives their sockets and a Context may be dropped while they still run. Thread-safe.

#include <memory>

namespace pong::client {

class Context {
 public:
  // A new context with one I/O thread.
  Context();

  // The transport's own context, for in-process servers that bind on it: the type is defined
  // in client/zmq_context.h, the only header that exposes the transport.
  struct Native;
  Native& native() const { return *native_; }

 private:
  std::shared_ptr<Native> native_;
};

}  // namespace pong::client
