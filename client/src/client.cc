#include "pong/client/client.h"

#include <fmt/format.h>

#include <cstddef>
#include <span>
#include <utility>

#include "client/src/batch_codec.h"
#include "client/src/connection.h"
#include "client/src/frame_cache.h"
#include "pong/client/server_error.h"
#include "pong/keys/curve_key.h"
#include "pong/v1/action_codec.h"

namespace pong::client {

struct Client::Impl {
  explicit Impl(Connection c) : connection(std::move(c)) {}

  // Sends `request` and waits for its reply in `response`; an Error reply becomes its Status.
  p2p::Status Call(pong::v1::Request& request, pong::v1::Response& response) {
    if (!in_flight.empty()) return BatchesInFlight();
    auto id = connection.Send(request);
    if (!id.ok()) return id.status();
    p2p::Status status = connection.Await(*id, response);
    // A timeout replaced the socket: whatever the server sent since is lost.
    if (status.code() == p2p::StatusCode::kUnavailable) frames.ForgetAll();
    return status;
  }

  // Reads an Observation reply of world `world_id` into `out` (through `frames`); on any
  // failure the world's next Step asks a full frame.
  p2p::Status TakeObservation(uint64_t world_id, p2p::Status call, pong::v1::Response& reply,
                              Observation& out) {
    if (call.ok() && !reply.has_observation()) {
      call = {p2p::StatusCode::kInternal, "expected an Observation reply"};
    }
    if (call.ok()) call = frames.Take(*reply.mutable_observation(), out);
    if (!call.ok()) frames.Forget(world_id);
    return call;
  }

  Connection connection;
  pong::v1::HandshakeReply server_info;
  // Reused on the Step hot path: the request always holds a Step, so only its fields change.
  pong::v1::Request step_request;
  pong::v1::Response step_response;
  // Batches: the reused request and the batches sent and not yet received (request id, item
  // count), oldest first.
  pong::v1::Request batch_request;
  std::vector<std::pair<uint64_t, size_t>> in_flight;
  // The worlds of the items of the batches in flight, in order (their results' worlds).
  std::vector<uint64_t> in_flight_worlds;
  // The last frame of each ROW_DELTA world.
  FrameCache frames;

  p2p::Status BatchesInFlight() const {
    return p2p::FailedPrecondition(
        fmt::format("{} batches sent with SendBatch are still in flight; ReceiveBatch their "
                    "replies first",
                    in_flight.size()));
  }
};

namespace {

p2p::Status UnexpectedReply(const char* call) {
  return {p2p::StatusCode::kInternal, std::string(call) + " got an unexpected reply kind"};
}

}  // namespace

p2p::Status LoadCurveKeys(const std::string& server_public_key_file,
                          const std::string& client_secret_key_file, ClientOptions& options) {
  if (server_public_key_file.empty() != client_secret_key_file.empty()) {
    return p2p::InvalidArgument(
        "CURVE needs both --server-public-key (the server's PREFIX.pub) and "
        "--client-secret-key (this client's PREFIX.key), or neither");
  }
  if (server_public_key_file.empty()) return p2p::Status::Ok();
  auto server_key = keys::ReadKeyFile(server_public_key_file, "--server-public-key");
  if (!server_key.ok()) return server_key.status();
  auto client_key = keys::ReadSecretKeyFile(client_secret_key_file, "--client-secret-key");
  if (!client_key.ok()) return client_key.status();
  options.server_public_key = *server_key;
  options.client_secret_key = *client_key;
  return p2p::Status::Ok();
}

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;
Client::~Client() = default;

Connection& Client::connection() { return impl_->connection; }

p2p::Result<Client> Client::Connect(const std::string& endpoint, ClientOptions options) {
  auto connection = Connection::Open(endpoint, options);
  if (!connection.ok()) return connection.status();
  auto impl = std::make_unique<Impl>(std::move(connection).value());
  pong::v1::Request request;
  auto* hs = request.mutable_handshake();
  hs->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
  hs->set_client_name(options.client_name);
  pong::v1::Response reply;
  if (auto s = impl->Call(request, reply); !s.ok()) return s;
  if (!reply.has_handshake()) return UnexpectedReply("Handshake");
  impl->server_info = std::move(*reply.mutable_handshake());
  return Client(std::move(impl));
}

const pong::v1::HandshakeReply& Client::server_info() const { return impl_->server_info; }
const std::string& Client::endpoint() const { return impl_->connection.endpoint(); }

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
  pong::v1::Response reply;
  if (auto s = impl_->Call(request, reply); !s.ok()) return s;
  if (!reply.has_create_world()) return UnexpectedReply("CreateWorld");
  const pong::v1::WorldSpec& spec = reply.create_world().spec();
  if (spec.encoding() == pong::v1::FRAME_ENCODING_ROW_DELTA) impl_->frames.Track(spec.world_id());
  return std::move(*reply.mutable_create_world()->mutable_spec());
}

p2p::Status Client::Reset(uint64_t world_id, std::optional<uint64_t> seed, Observation& out) {
  pong::v1::Request request;
  request.mutable_reset()->set_world_id(world_id);
  if (seed) request.mutable_reset()->set_seed(*seed);
  pong::v1::Response reply;
  const p2p::Status call = impl_->Call(request, reply);
  return impl_->TakeObservation(world_id, call, reply, out);
}

p2p::Result<Observation> Client::Reset(uint64_t world_id, std::optional<uint64_t> seed) {
  Observation obs;
  if (auto s = Reset(world_id, seed, obs); !s.ok()) return s;
  return obs;
}

p2p::Status Client::Step(uint64_t world_id, Action action, Observation& out) {
  Impl& s = *impl_;
  auto* step = s.step_request.mutable_step();
  step->set_world_id(world_id);
  step->set_action(pong::v1::ActionToProto(action));
  step->set_full_frame(s.frames.WantsFullFrame(world_id));
  const p2p::Status call = s.Call(s.step_request, s.step_response);
  return s.TakeObservation(world_id, call, s.step_response, out);
}

p2p::Result<Observation> Client::Step(uint64_t world_id, Action action) {
  Observation obs;
  if (auto s = Step(world_id, action, obs); !s.ok()) return s;
  return obs;
}

p2p::Status Client::CloseWorld(uint64_t world_id) {
  pong::v1::Request request;
  request.mutable_close_world()->set_world_id(world_id);
  impl_->frames.Drop(world_id);
  pong::v1::Response reply;
  return impl_->Call(request, reply);
}

p2p::Result<pong::v1::ListWorldsReply> Client::ListWorlds(bool all_clients) {
  pong::v1::Request request;
  request.mutable_list_worlds()->set_all_clients(all_clients);
  pong::v1::Response reply;
  if (auto s = impl_->Call(request, reply); !s.ok()) return s;
  if (!reply.has_list_worlds()) return UnexpectedReply("ListWorlds");
  return std::move(*reply.mutable_list_worlds());
}

p2p::Result<pong::v1::GroundTruth> Client::GetGroundTruth(uint64_t world_id) {
  pong::v1::Request request;
  request.mutable_get_ground_truth()->set_world_id(world_id);
  pong::v1::Response reply;
  if (auto s = impl_->Call(request, reply); !s.ok()) return s;
  if (!reply.has_ground_truth()) return UnexpectedReply("GetGroundTruth");
  return std::move(*reply.mutable_ground_truth());
}

p2p::Status Client::RunBatch(std::span<const BatchItem> items, std::vector<BatchResult>& results) {
  if (!impl_->in_flight.empty()) return impl_->BatchesInFlight();
  if (auto s = SendBatch(items); !s.ok()) return s;
  return ReceiveBatch(results);
}

p2p::Status Client::SendBatch(std::span<const BatchItem> items) {
  Impl& s = *impl_;
  EncodeBatch(items, s.frames, s.batch_request);
  auto id = s.connection.Send(s.batch_request);
  if (!id.ok()) return id.status();
  s.in_flight.emplace_back(*id, items.size());
  for (const BatchItem& item : items) s.in_flight_worlds.push_back(item.world_id);
  return p2p::Status::Ok();
}

p2p::Status Client::ReceiveBatch(std::vector<BatchResult>& results) {
  Impl& s = *impl_;
  if (s.in_flight.empty()) {
    return p2p::FailedPrecondition("no batch in flight: SendBatch one before ReceiveBatch");
  }
  const uint64_t id = s.in_flight.front().first;
  const size_t items = s.in_flight.front().second;
  // The oldest batch's worlds; erased from the front once its reply is read (no allocation:
  // the vector keeps its capacity).
  const std::span<const uint64_t> worlds(s.in_flight_worlds.data(), items);
  const auto done = [&s, items] {
    s.in_flight.erase(s.in_flight.begin());
    s.in_flight_worlds.erase(s.in_flight_worlds.begin(),
                             s.in_flight_worlds.begin() + static_cast<std::ptrdiff_t>(items));
  };
  const auto lost = [&s, worlds] {
    for (const uint64_t world : worlds) s.frames.Forget(world);
  };
  pong::v1::Response* reply = nullptr;
  while (true) {
    if (auto status = s.connection.ReceiveReply(reply); !status.ok()) {
      if (status.code() == p2p::StatusCode::kUnavailable) {
        // A timeout replaced the socket: no reply in flight will come.
        s.frames.ForgetAll();
        s.in_flight.clear();
        s.in_flight_worlds.clear();
        return status;
      }
      lost();  // the oldest batch's reply did not parse
      done();
      return status;
    }
    // Skip replies to earlier requests nobody collected; 0: the server could not parse the
    // request, so it could not echo the id.
    if (reply->request_id() == id || reply->request_id() == 0) break;
  }
  p2p::Status status;
  if (reply->has_error()) {
    status = StatusFromError(reply->error());
  } else if (!reply->has_batch()) {
    status = UnexpectedReply("Batch");
  } else {
    status = TakeBatchReply(*reply->mutable_batch(), worlds, s.frames, results);
  }
  if (!status.ok()) lost();
  done();
  return status;
}

size_t Client::batches_in_flight() const { return impl_->in_flight.size(); }

}  // namespace pong::client
