#include "pong/client/request_channel.h"

#include "client/src/connection.h"

namespace pong::client {

RequestChannel::RequestChannel(Client& client) : connection_(&client.connection()) {}

p2p::Result<uint64_t> RequestChannel::Send(pong::v1::Request& request) {
  return connection_->Send(request);
}

p2p::Result<pong::v1::Response> RequestChannel::Receive() {
  pong::v1::Response response;
  if (auto s = connection_->Receive(response); !s.ok()) return s;
  return response;
}

p2p::Result<pong::v1::Response> RequestChannel::Call(pong::v1::Request& request) {
  auto id = connection_->Send(request);
  if (!id.ok()) return id.status();
  pong::v1::Response response;
  if (auto s = connection_->Await(*id, response); !s.ok()) return s;
  return response;
}

}  // namespace pong::client
