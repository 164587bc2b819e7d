#include "client/src/connection.h"

#include <fmt/format.h>

#include "client/src/curve_socket.h"
#include "client/src/in_process_transport.h"
#include "client/src/wire_reader.h"
#include "client/src/zmq_transport.h"
#include "pong/client/frame_decoding.h"
#include "pong/client/server_error.h"

namespace pong::client {

namespace {

// True when the serialized Response `bytes` holds an Observation (a Step or Reset reply).
bool HoldsObservation(std::string_view bytes) {
  WireReader reader(bytes);
  WireReader::Field field;
  while (reader.Next(field)) {
    if (field.number == pong::v1::Response::kObservationFieldNumber && field.length_delimited) {
      return true;
    }
  }
  return false;
}

// Parses the serialized Response `bytes` into `response` as ParseFromArray would. An
// Observation reply after another one (a lock-step Step's) is parsed into the previous reply's
// observation and frame, which ParseFromArray would delete and allocate again.
bool ParseResponse(std::string_view bytes, pong::v1::Response& response) {
  if (!response.has_observation() || !HoldsObservation(bytes)) {
    return response.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()));
  }
  pong::v1::Observation* observation = response.release_observation();
  ClearKeepingFrame(*observation);
  response.Clear();
  response.set_allocated_observation(observation);
  return response.ParseFrom<pong::v1::Response::kMerge>(
      google::protobuf::StringPiece(bytes.data(), bytes.size()));
}

}  // namespace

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

p2p::Status Connection::ReceiveReply(ReplyView& reply) { return transport_->Receive(reply); }

p2p::Status Connection::NotAResponse(size_t size) const {
  return {p2p::StatusCode::kDataLoss,
          fmt::format("reply from {} is not a pong.v1.Response ({} bytes); is that "
                      "endpoint a pong-server?",
                      endpoint_, size)};
}

p2p::Status Connection::Receive(pong::v1::Response& response) {
  ReplyView reply;
  if (auto s = transport_->Receive(reply); !s.ok()) return s;
  if (reply.message != nullptr) {
    response.Swap(reply.message);
    return p2p::Status::Ok();
  }
  if (!ParseResponse(reply.bytes, response)) {
    return NotAResponse(reply.bytes.size());
  }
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
