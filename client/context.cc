#include "client/context.h"

#include "client/zmq_context.h"

namespace pong::client {

Context::Context() : native_(std::make_shared<Native>()) {}

}  // namespace pong::client
