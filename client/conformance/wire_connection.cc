#include "client/conformance/wire_connection.h"

#include <utility>

namespace pong::conformance {

void CurveClientKeys::Apply(zmq::socket_t& socket) const {
  if (server_public_key.empty()) return;
  socket.set(zmq::sockopt::curve_serverkey, server_public_key);
  socket.set(zmq::sockopt::curve_publickey, client_public_key);
  socket.set(zmq::sockopt::curve_secretkey, client_secret_key);
}

WireConnection::WireConnection(zmq::context_t& context, std::string endpoint, zmq::socket_type type,
                               int timeout_ms, CurveClientKeys keys, std::string routing_id)
    : context_(&context),
      endpoint_(std::move(endpoint)),
      type_(type),
      timeout_ms_(timeout_ms),
      keys_(std::move(keys)),
      routing_id_(std::move(routing_id)) {
  Open();
}

void WireConnection::Open() {
  socket_ = zmq::socket_t(*context_, type_);
  socket_.set(zmq::sockopt::linger, 0);
  // An IPv6 endpoint (tcp://[::1]:PORT) needs ZMQ_IPV6; IPv4 ones still connect with it.
  socket_.set(zmq::sockopt::ipv6, true);
  keys_.Apply(socket_);
  if (!routing_id_.empty()) socket_.set(zmq::sockopt::routing_id, routing_id_);
  socket_.connect(endpoint_);
}

void WireConnection::SendBytes(std::string_view bytes) {
  socket_.send(zmq::buffer(bytes.data(), bytes.size()), zmq::send_flags::none);
}

void WireConnection::SendFrames(std::initializer_list<std::string_view> frames) {
  size_t left = frames.size();
  for (const std::string_view frame : frames) {
    socket_.send(zmq::buffer(frame.data(), frame.size()),
                 --left > 0 ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
}

uint64_t WireConnection::Send(pong::v1::Request& request) {
  request.set_request_id(next_id_++);
  SendBytes(request.SerializeAsString());
  return request.request_id();
}

std::optional<pong::v1::Response> WireConnection::Receive() {
  zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, std::chrono::milliseconds(timeout_ms_)) == 0) {
    Open();  // a REQ socket waiting for a reply cannot send again; a DEALER could get it late
    return std::nullopt;
  }
  zmq::message_t message;
  if (!socket_.recv(message, zmq::recv_flags::none)) return std::nullopt;
  pong::v1::Response response;
  if (!response.ParseFromArray(message.data(), static_cast<int>(message.size()))) {
    return std::nullopt;
  }
  return response;
}

std::optional<pong::v1::Response> WireConnection::Call(pong::v1::Request& request) {
  Send(request);
  return Receive();
}

}  // namespace pong::conformance
