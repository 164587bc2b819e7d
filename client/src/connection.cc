#include "client/src/connection.h"

#include "client/src/curve_socket.h"
#include "client/src/in_process_transport.h"
#include "client/src/zmq_transport.h"
#include "pong/client/server_error.h"

namespace pong::client {

Connection::Connection(std::string endpoint, std::unique_ptr<Transport> transport)
    : endpoint_(std::move(endpoint)), transport_(std::move(transport)) {}

p2p::Result<Connection> Connection::Open(std::string endpoint, const ClientOptions& options) {
  if (auto s = CheckCurveKeys(options.server_public_key, options.client_secret_key); !s.ok()) {
    return s;
  }
  const Context context = options.context ? *options.context : Context();
  // An in-process server is plain: a client with CURVE keys goes to the socket, which reports
  // the failed authentication as any server would.
  if (options.server_public_key.empty()) {
    if (std::shared_ptr<InProcessService> service = context.Offered(endpoint)) {
      auto transport = std::make_unique<InProcessTransport>(endpoint, service);
      return Connection(std::move(endpoint), std::move(transport));
    }
  }
  auto transport = ZmqTransport::Open(endpoint, context, options.timeout_ms, options.busy_poll_us,
                                      options.server_public_key, options.client_secret_key);
  if (!transport.ok()) return transport.status();
  return Connection(std::move(endpoint), std::move(transport).value());
}

p2p::Result<uint64_t> Connection::Send(pong::v1::Request& request) {
  request.set_request_id(next_request_id_++);
  if (auto s = transport_->Send(request); !s.ok()) return s;
  return request.request_id();
}

p2p::Status Connection::ReceiveReply(pong::v1::Response*& reply) {
  return transport_->Receive(reply);
}

p2p::Status Connection::Receive(pong::v1::Response& response) {
  pong::v1::Response* reply = nullptr;
  if (auto s = transport_->Receive(reply); !s.ok()) return s;
  response.Swap(reply);
  return p2p::Status::Ok();
}

p2p::Status Connection::Await(uint64_t id, pong::v1::Response& response) {
  while (true) {
    if (auto s = Receive(response); !s.ok()) return s;
    // 0: the server could not parse the request, so it could not echo the id.
    if (response.request_id() != id && response.request_id() != 0) continue;
    if (response.has_error()) return StatusFromError(response.error());
    return p2p::Status::Ok();
  }
}

}  // namespace pong::client
