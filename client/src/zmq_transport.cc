#include "client/src/zmq_transport.h"

#include <fmt/format.h>

#include <algorithm>
#include <random>

#include "client/embedding/zmq_context.h"
#include "client/src/curve_socket.h"

namespace pong::client {
namespace {

// 16 bytes from the operating system's entropy, the first non-zero (ZeroMQ reserves routing
// ids that start with a zero byte). Not a seed of anything simulated: runs stay deterministic.
std::string NewRoutingId() {
  std::random_device entropy;
  std::string id(16, '\0');
  for (size_t i = 0; i < id.size(); i += 4) {
    const uint32_t r = entropy();
    for (size_t b = 0; b < 4; ++b) id[i + b] = static_cast<char>((r >> (8 * b)) & 0xff);
  }
  id[0] = static_cast<char>(1 + static_cast<uint8_t>(id[0]) % 255);
  return id;
}

}  // namespace

ZmqTransport::ZmqTransport(std::string endpoint, Context context, int timeout_ms, int busy_poll_us,
                           std::string server_public_key, std::string client_secret_key)
    : endpoint_(std::move(endpoint)),
      timeout_ms_(timeout_ms),
      busy_poll_(std::max(busy_poll_us, 0)),
      server_public_key_(std::move(server_public_key)),
      client_secret_key_(std::move(client_secret_key)),
      routing_id_(NewRoutingId()),
      context_(std::move(context)) {}

p2p::Result<std::unique_ptr<ZmqTransport>> ZmqTransport::Open(std::string endpoint, Context context,
                                                              int timeout_ms, int busy_poll_us,
                                                              std::string server_public_key,
                                                              std::string client_secret_key) {
  std::unique_ptr<ZmqTransport> transport(
      new ZmqTransport(std::move(endpoint), std::move(context), timeout_ms, busy_poll_us,
                       std::move(server_public_key), std::move(client_secret_key)));
  if (auto s = transport->OpenSocket(); !s.ok()) return s;
  return transport;
}

p2p::Status ZmqTransport::OpenSocket() {
  try {
    socket_ = zmq::socket_t(context_.native().zmq, zmq::socket_type::dealer);
    socket_.set(zmq::sockopt::linger, 0);
    socket_.set(zmq::sockopt::rcvtimeo, timeout_ms_);
    socket_.set(zmq::sockopt::routing_id, zmq::buffer(routing_id_));
    ApplyCurveKeys(socket_, server_public_key_, client_secret_key_);
    socket_.connect(endpoint_);
  } catch (const zmq::error_t& e) {
    return p2p::InvalidArgument(
        fmt::format("cannot connect to '{}': {}; endpoints look like tcp://127.0.0.1:5555",
                    endpoint_, e.what()));
  }
  return p2p::Status::Ok();
}

p2p::Status ZmqTransport::Unavailable() const {
  if (!server_public_key_.empty()) {
    // A CURVE handshake the server refuses looks like silence to the client: say what to check.
    return p2p::Unavailable(fmt::format(
        "authentication failed or server unreachable at {}: no reply within {} ms over CURVE; "
        "check that --server-public-key is the server's public key (the .pub of its "
        "--curve-secret-key), that this client's public key is in the server's "
        "--authorized-keys, and that pong-server is running there",
        endpoint_, timeout_ms_));
  }
  return p2p::Unavailable(
      fmt::format("server unavailable at {}: no reply within {} ms; is pong-server running "
                  "there (pong-server --bind {})? A server with CURVE on needs "
                  "--server-public-key and --client-secret-key",
                  endpoint_, timeout_ms_, endpoint_));
}

p2p::Status ZmqTransport::Send(const pong::v1::Request& request) {
  request.SerializeToString(&out_buffer_);
  try {
    if (!socket_.send(zmq::buffer(out_buffer_), zmq::send_flags::dontwait)) return Unavailable();
  } catch (const zmq::error_t& e) {
    return p2p::Unavailable(fmt::format("send to {} failed: {}", endpoint_, e.what()));
  }
  return p2p::Status::Ok();
}

bool ZmqTransport::ReceiveMessage() {
  if (busy_poll_.count() > 0) {
    // Each non-blocking receive that finds nothing is a look at the socket's mailbox (a
    // system call); spinning on them catches a reply without the wake-up of a blocked thread.
    const auto until = std::chrono::steady_clock::now() + busy_poll_;
    do {
      if (socket_.recv(reply_, zmq::recv_flags::dontwait)) return true;
    } while (std::chrono::steady_clock::now() < until);
  }
  // A blocking receive with the socket's timeout (ZMQ_RCVTIMEO).
  return socket_.recv(reply_).has_value();
}

p2p::Status ZmqTransport::Receive(pong::v1::Response*& reply) {
  try {
    if (!ReceiveMessage()) {
      // The Lazy Pirate rule: a fresh socket (with the same routing id, so the server still
      // knows this client). A late reply may still reach it; Await skips it by its request
      // id. Should reopening fail, the next Send reports why.
      (void)OpenSocket();
      return Unavailable();
    }
  } catch (const zmq::error_t& e) {
    return p2p::Unavailable(fmt::format("receive from {} failed: {}", endpoint_, e.what()));
  }
  if (!parser_.Parse(std::string_view(static_cast<const char*>(reply_.data()), reply_.size()),
                     response_)) {
    return {p2p::StatusCode::kDataLoss,
            fmt::format("reply from {} is not a pong.v1.Response ({} bytes); is that "
                        "endpoint a pong-server?",
                        endpoint_, reply_.size())};
  }
  reply = &response_;
  return p2p::Status::Ok();
}

}  // namespace pong::client
