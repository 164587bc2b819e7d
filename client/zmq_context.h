#pragma once

// The ZeroMQ context behind a client::Context, for code that binds its own sockets in the same
// context as the clients (an in-process server on inproc://, see server/embedded_server.h).
// Clients and tools never need it: client/client.h exposes no transport type.

#include <zmq.hpp>

#include "client/context.h"

namespace pong::client {

struct Context::Native {
  zmq::context_t zmq{1};
};

}  // namespace pong::client
