#include "client/client.h"

#include <fmt/format.h>

#include <zmq.hpp>

namespace pong::client {
namespace {

p2p::StatusCode CodeFromWire(pong::v1::ErrorCode code) {
  switch (code) {
    case pong::v1::ERROR_CODE_INVALID_ARGUMENT:
    case pong::v1::ERROR_CODE_VERSION_MISMATCH:
      return p2p::StatusCode::kInvalidArgument;
    case pong::v1::ERROR_CODE_NOT_FOUND:
      return p2p::StatusCode::kNotFound;
    case pong::v1::ERROR_CODE_FAILED_PRECONDITION:
    case pong::v1::ERROR_CODE_PERMISSION_DENIED:
      return p2p::StatusCode::kFailedPrecondition;
    case pong::v1::ERROR_CODE_TOO_LARGE:
    case pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED:
      return p2p::StatusCode::kResourceExhausted;
    case pong::v1::ERROR_CODE_MALFORMED:
      return p2p::StatusCode::kDataLoss;
    case pong::v1::ERROR_CODE_UNKNOWN_REQUEST:
      return p2p::StatusCode::kUnimplemented;
    default:
      return p2p::StatusCode::kInternal;
  }
}

}  // namespace

p2p::Status StatusFromError(const pong::v1::Error& error) {
  return {
      CodeFromWire(error.code()),
      fmt::format("server error {}: {}", pong::v1::ErrorCode_Name(error.code()), error.message())};
}

p2p::Status DecodeFrame(const pong::v1::Frame& wire, p2p::BitFrame& out) {
  const int w = static_cast<int>(wire.width());
  const int h = static_cast<int>(wire.height());
  if (w <= 0 || h <= 0 || w > 1 << 14 || h > 1 << 14) {
    return p2p::InvalidArgument(fmt::format("frame has a bad size {} x {}", w, h));
  }
  const std::string& data = wire.data();
  const size_t pixels = static_cast<size_t>(w) * h;
  switch (wire.encoding()) {
    case pong::v1::FRAME_ENCODING_UNSPECIFIED:
    case pong::v1::FRAME_ENCODING_PACKED_BITS: {
      if (data.size() != p2p::BitFrame::PackedSize(w, h)) break;
      out.Assign(w, h, std::span(reinterpret_cast<const uint8_t*>(data.data()), data.size()));
      return p2p::Status::Ok();
    }
    case pong::v1::FRAME_ENCODING_BYTES: {
      if (data.size() != pixels) break;
      if (out.width() != w || out.height() != h) out = p2p::BitFrame(w, h);
      out.Clear();
      auto bytes = out.mutable_bytes();
      for (size_t i = 0; i < pixels; ++i) {
        if (data[i] != 0) bytes[i >> 3] |= static_cast<uint8_t>(0x80u >> (i & 7));
      }
      return p2p::Status::Ok();
    }
    default:
      return p2p::InvalidArgument(fmt::format("frame encoding {} is unknown to this client",
                                              static_cast<int>(wire.encoding())));
  }
  return p2p::InvalidArgument(
      fmt::format("frame data is {} bytes, which does not fit {} x {} in "
                  "encoding {}",
                  data.size(), w, h, pong::v1::FrameEncoding_Name(wire.encoding())));
}

cv::Mat ToMat(const p2p::BitFrame& frame, uint8_t on_value) {
  cv::Mat mat(frame.height(), frame.width(), CV_8UC1, cv::Scalar(0));
  const auto bytes = frame.bytes();
  for (int y = 0; y < frame.height(); ++y) {
    auto* row = mat.ptr<uint8_t>(y);
    for (int x = 0; x < frame.width(); ++x) {
      const size_t i = static_cast<size_t>(y) * frame.width() + x;
      if ((bytes[i >> 3] >> (7 - (i & 7))) & 1) row[x] = on_value;
    }
  }
  return mat;
}

struct Client::Impl {
  Impl(const std::string& ep, ClientOptions opts) : endpoint(ep), options(std::move(opts)) {
    if (options.context == nullptr) {
      own_context = std::make_unique<zmq::context_t>(1);
      options.context = own_context.get();
    }
  }

  // (Re)creates the DEALER socket: after a timeout a late reply must not be mistaken for the
  // answer to the next request (the Lazy Pirate pattern).
  p2p::Status OpenSocket() {
    try {
      socket = zmq::socket_t(*options.context, zmq::socket_type::dealer);
      socket.set(zmq::sockopt::linger, 0);
      socket.set(zmq::sockopt::rcvtimeo, options.timeout_ms);
      socket.connect(endpoint);
    } catch (const zmq::error_t& e) {
      return p2p::InvalidArgument(
          fmt::format("cannot connect to '{}': {}; endpoints look like tcp://127.0.0.1:5555",
                      endpoint, e.what()));
    }
    return p2p::Status::Ok();
  }

  p2p::Status Unavailable() {
    return p2p::Unavailable(
        fmt::format("server unavailable at {}: no reply within {} ms; is pong-server running "
                    "there (pong-server --bind {})?",
                    endpoint, options.timeout_ms, endpoint));
  }

  // Waits for the next reply and parses it into `response`.
  p2p::Status ReceiveInto(pong::v1::Response& response) {
    zmq::message_t msg;
    try {
      // A blocking receive with the socket's timeout (ZMQ_RCVTIMEO): fewer system calls per
      // reply than zmq_poll followed by a receive.
      if (!socket.recv(msg)) {
        auto status = Unavailable();
        (void)OpenSocket();
        return status;
      }
    } catch (const zmq::error_t& e) {
      return p2p::Unavailable(fmt::format("receive from {} failed: {}", endpoint, e.what()));
    }
    if (!response.ParseFromArray(msg.data(), static_cast<int>(msg.size()))) {
      return {p2p::StatusCode::kDataLoss,
              fmt::format("reply from {} is not a pong.v1.Response ({} bytes); is that "
                          "endpoint a pong-server?",
                          endpoint, msg.size())};
    }
    return p2p::Status::Ok();
  }

  // Waits for the reply to request `id` (skipping replies to earlier pipelined requests the
  // caller did not collect); an Error reply becomes a Status.
  p2p::Status Await(uint64_t id, pong::v1::Response& response) {
    while (true) {
      if (auto s = ReceiveInto(response); !s.ok()) return s;
      if (response.request_id() != id && response.request_id() != 0) continue;
      if (response.has_error()) return StatusFromError(response.error());
      return p2p::Status::Ok();
    }
  }

  std::string endpoint;
  ClientOptions options;
  std::unique_ptr<zmq::context_t> own_context;
  zmq::socket_t socket;
  uint64_t next_request_id = 1;
  pong::v1::HandshakeReply server_info;
  std::string out_buffer;
  pong::v1::Request step_request;  // reused on the Step hot path
  pong::v1::Response step_response;
};

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;
Client::~Client() = default;

p2p::Result<Client> Client::Connect(const std::string& endpoint, ClientOptions options) {
  auto impl = std::make_unique<Impl>(endpoint, std::move(options));
  if (auto s = impl->OpenSocket(); !s.ok()) return s;
  Client client(std::move(impl));
  pong::v1::Request request;
  auto* hs = request.mutable_handshake();
  hs->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
  hs->set_client_name(client.impl_->options.client_name);
  auto reply = client.Call(request);
  if (!reply.ok()) return reply.status();
  client.impl_->server_info = reply->handshake();
  return client;
}

const pong::v1::HandshakeReply& Client::server_info() const { return impl_->server_info; }
const std::string& Client::endpoint() const { return impl_->endpoint; }

p2p::Result<uint64_t> Client::Send(pong::v1::Request& request) {
  Impl& s = *impl_;
  request.set_request_id(s.next_request_id++);
  request.SerializeToString(&s.out_buffer);
  try {
    if (!s.socket.send(zmq::buffer(s.out_buffer), zmq::send_flags::dontwait)) {
      return s.Unavailable();
    }
  } catch (const zmq::error_t& e) {
    return p2p::Unavailable(fmt::format("send to {} failed: {}", s.endpoint, e.what()));
  }
  return request.request_id();
}

p2p::Result<pong::v1::Response> Client::Receive() {
  pong::v1::Response response;
  if (auto s = impl_->ReceiveInto(response); !s.ok()) return s;
  return response;
}

p2p::Result<pong::v1::Response> Client::Call(pong::v1::Request& request) {
  auto id = Send(request);
  if (!id.ok()) return id.status();
  pong::v1::Response response;
  if (auto s = impl_->Await(*id, response); !s.ok()) return s;
  return response;
}

p2p::Result<pong::v1::WorldSpec> Client::CreateWorld(const pong::v1::WorldConfig& overrides,
                                                     uint64_t seed,
                                                     pong::v1::FrameEncoding encoding,
                                                     double tick_rate_hz) {
  pong::v1::Request request;
  auto* create = request.mutable_create_world();
  *create->mutable_config() = overrides;
  create->set_seed(seed);
  create->set_encoding(encoding);
  create->set_tick_rate_hz(tick_rate_hz);
  auto reply = Call(request);
  if (!reply.ok()) return reply.status();
  if (!reply->has_create_world()) {
    return p2p::Status(p2p::StatusCode::kInternal, "CreateWorld got an unexpected reply kind");
  }
  return reply->create_world().spec();
}

namespace {

p2p::Status ToObservation(const pong::v1::Response& reply, Observation& out) {
  if (!reply.has_observation()) {
    return {p2p::StatusCode::kInternal, "expected an Observation reply"};
  }
  const auto& o = reply.observation();
  if (auto s = DecodeFrame(o.frame(), out.frame); !s.ok()) return s;
  out.world_id = o.world_id();
  out.reward = o.reward();
  out.terminated = o.terminated();
  out.truncated = o.truncated();
  out.episode = o.episode();
  out.step = o.step();
  return p2p::Status::Ok();
}

}  // namespace

p2p::Result<Observation> Client::Reset(uint64_t world_id, std::optional<uint64_t> seed) {
  pong::v1::Request request;
  request.mutable_reset()->set_world_id(world_id);
  if (seed) request.mutable_reset()->set_seed(*seed);
  auto reply = Call(request);
  if (!reply.ok()) return reply.status();
  Observation obs;
  if (auto s = ToObservation(*reply, obs); !s.ok()) return s;
  return obs;
}

p2p::Status Client::Step(uint64_t world_id, Action action, Observation& out) {
  Impl& s = *impl_;
  s.step_request.Clear();
  auto* step = s.step_request.mutable_step();
  step->set_world_id(world_id);
  step->set_action(static_cast<pong::v1::Action>(static_cast<int>(action) + 1));
  auto id = Send(s.step_request);
  if (!id.ok()) return id.status();
  // The hot path: parse into the reused response to keep allocation out of each step.
  if (auto status = s.Await(*id, s.step_response); !status.ok()) return status;
  return ToObservation(s.step_response, out);
}

p2p::Result<Observation> Client::Step(uint64_t world_id, Action action) {
  Observation obs;
  if (auto s = Step(world_id, action, obs); !s.ok()) return s;
  return obs;
}

p2p::Status Client::CloseWorld(uint64_t world_id) {
  pong::v1::Request request;
  request.mutable_close_world()->set_world_id(world_id);
  auto reply = Call(request);
  return reply.ok() ? p2p::Status::Ok() : reply.status();
}

p2p::Result<pong::v1::ListWorldsReply> Client::ListWorlds() {
  pong::v1::Request request;
  request.mutable_list_worlds();
  auto reply = Call(request);
  if (!reply.ok()) return reply.status();
  return reply->list_worlds();
}

p2p::Result<pong::v1::GroundTruth> Client::GetGroundTruth(uint64_t world_id) {
  pong::v1::Request request;
  request.mutable_get_ground_truth()->set_world_id(world_id);
  auto reply = Call(request);
  if (!reply.ok()) return reply.status();
  return reply->ground_truth();
}

struct StreamSubscriber::Impl {
  std::unique_ptr<zmq::context_t> own_context;
  zmq::socket_t socket;
};

StreamSubscriber::StreamSubscriber(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StreamSubscriber::StreamSubscriber(StreamSubscriber&&) noexcept = default;
StreamSubscriber& StreamSubscriber::operator=(StreamSubscriber&&) noexcept = default;
StreamSubscriber::~StreamSubscriber() = default;

p2p::Result<StreamSubscriber> StreamSubscriber::Connect(const std::string& stream_endpoint,
                                                        std::optional<uint64_t> world_id,
                                                        zmq::context_t* context) {
  auto impl = std::make_unique<Impl>();
  if (context == nullptr) {
    impl->own_context = std::make_unique<zmq::context_t>(1);
    context = impl->own_context.get();
  }
  try {
    impl->socket = zmq::socket_t(*context, zmq::socket_type::sub);
    impl->socket.set(zmq::sockopt::linger, 0);
    const std::string topic = world_id ? fmt::format("world/{}/", *world_id) : "world/";
    impl->socket.set(zmq::sockopt::subscribe, topic);
    impl->socket.connect(stream_endpoint);
  } catch (const zmq::error_t& e) {
    return p2p::InvalidArgument(
        fmt::format("cannot subscribe to '{}': {}", stream_endpoint, e.what()));
  }
  return StreamSubscriber(std::move(impl));
}

std::optional<pong::v1::StreamFrame> StreamSubscriber::Next(int timeout_ms) {
  try {
    zmq::pollitem_t item{impl_->socket.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(timeout_ms));
    if (!(item.revents & ZMQ_POLLIN)) return std::nullopt;
    zmq::message_t topic;
    zmq::message_t body;
    if (!impl_->socket.recv(topic, zmq::recv_flags::dontwait)) return std::nullopt;
    if (!topic.more() || !impl_->socket.recv(body, zmq::recv_flags::dontwait)) {
      return std::nullopt;
    }
    pong::v1::StreamFrame frame;
    if (!frame.ParseFromArray(body.data(), static_cast<int>(body.size()))) return std::nullopt;
    return frame;
  } catch (const zmq::error_t&) {
    return std::nullopt;
  }
}

}  // namespace pong::client
