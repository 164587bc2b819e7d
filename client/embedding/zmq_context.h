#pragma once

// The ZeroMQ context behind a client::Context, for code that binds its own sockets in the same
// context as the clients (an in-process server on inproc://, see embedded/embedded_server.h).
// Clients and tools never need it: pong/client/client.h exposes no transport type.

#include <zmq.hpp>

#include "pong/client/context.h"

namespace pong::client {

struct Context::Native {
  zmq::context_t zmq{1};
};

}  // namespace pong::client
