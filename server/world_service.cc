#include "server/world_service.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <exception>
#include <vector>

#include "pong/common/bit_frame.h"
#include "pong/v1/error_codes.h"
#include "server/codec.h"
#include "server/world/world.h"

namespace pong::server {

using pong::v1::ErrorCode;

struct WorldService::Hosted {
  uint64_t id;
  std::string owner;   // Caller::client of the client that created it
  std::string topic;   // its stream topic, "world/<id>/"
  world::World world;  // holds its rendered frame
  pong::v1::FrameEncoding encoding;
  RowRunEncoder row_runs;  // holds the world's last frame encoded, to encode what changed
  double tick_rate_hz;
  Clock::duration period;  // between two real-time ticks; zero for a lock-step world
  uint64_t memory_bytes;   // WorldMemoryBytes, counted against the server's budget
  Clock::time_point last_touch;
  Clock::time_point next_tick;
  world::Action latest_action = world::Action::kSteady;
  // The latest observation of a real-time world (it answers Step at any time); for a
  // lock-step world, the one after its last Reset.
  pong::v1::Observation observation;
  // A ROW_DELTA world's reply frames so far: the number of the last one, the base of the next
  // delta (row_runs holds that frame).
  uint64_t frames_sent = 0;
};

namespace {

// Adds `n` to a counter (relaxed: counters order nothing).
void Bump(std::atomic<uint64_t>& counter, uint64_t n = 1) {
  counter.fetch_add(n, std::memory_order_relaxed);
}

// The request parse buffer of this thread, reused so that a request costs no allocation.
pong::v1::Request& ParseBuffer() {
  thread_local pong::v1::Request request;
  return request;
}

// The world a Reset, Step, CloseWorld or GetGroundTruth names; 0 for any other request.
uint64_t WorldOf(const pong::v1::Request& request) {
  switch (request.kind_case()) {
    case pong::v1::Request::kReset:
      return request.reset().world_id();
    case pong::v1::Request::kStep:
      return request.step().world_id();
    case pong::v1::Request::kCloseWorld:
      return request.close_world().world_id();
    case pong::v1::Request::kGetGroundTruth:
      return request.get_ground_truth().world_id();
    default:
      return 0;
  }
}

// The world a batch item names.
uint64_t WorldOf(const pong::v1::BatchItem& item) {
  return item.has_reset() ? item.reset().world_id() : item.step().world_id();
}

// The most ticks one world takes in one Tick() call, however far behind its schedule it is.
constexpr int kMaxCatchUpTicks = 4;

constexpr const char* kWorldHint =
    "create one with CreateWorld, or ListWorlds to see the open ones";

// Fills an Observation from the hosted world's current state and frame (`frame`, its last
// Render, whose redrawn rows spare the encoder comparing the rest). On a ROW_DELTA world the
// frame is the next of `frames_sent`, a key frame when `key` (else a delta against the frame
// row_runs last encoded); on any other world it has no number.
void FillObservation(uint64_t id, const world::World& w, const p2p::BitFrame& frame,
                     pong::v1::FrameEncoding encoding, RowRunEncoder& row_runs,
                     uint64_t& frames_sent, bool key, double reward, pong::v1::Observation& o) {
  o.set_world_id(id);
  pong::v1::Frame& wire = *o.mutable_frame();
  if (encoding == pong::v1::FRAME_ENCODING_ROW_DELTA) {
    EncodeDeltaFrame(frame, ++frames_sent, key, row_runs, wire, FrameChanges::Of(w));
  } else if (encoding == pong::v1::FRAME_ENCODING_ROW_RUNS) {
    EncodeFrame(frame, encoding, row_runs, wire, FrameChanges::Of(w));
  } else {
    EncodeFrame(frame, encoding, wire);
  }
  o.set_reward(reward);
  o.set_terminated(w.state().terminated);
  o.set_truncated(w.state().truncated);
  o.set_episode(static_cast<uint32_t>(w.state().episode));
  o.set_step(static_cast<uint32_t>(w.state().step));
}

std::string Topic(uint64_t id) { return fmt::format("world/{}/", id); }

}  // namespace

uint64_t WorldMemoryBytes(uint64_t width, uint64_t height, pong::v1::FrameEncoding encoding) {
  const uint64_t packed = p2p::PackedSize(static_cast<int>(width), static_cast<int>(height));
  const uint64_t largest = MaxEncodedFrameBytes(width, height, encoding);
  // A ROW_RUNS world's RowRunEncoder holds one more packed frame, its encoding and a row offset
  // per row; a ROW_DELTA world's the same (its key frames' encoding ROW_RUNS) and 4 bytes per
  // 64 of a packed frame.
  const uint64_t runs = MaxEncodedFrameBytes(width, height, pong::v1::FRAME_ENCODING_ROW_RUNS);
  uint64_t encoder = 0;
  if (encoding == pong::v1::FRAME_ENCODING_ROW_RUNS) encoder = packed + runs + 4 * height;
  if (encoding == pong::v1::FRAME_ENCODING_ROW_DELTA) {
    encoder = packed + runs + 4 * height + 4 * ((packed + 63) / 64);
  }
  return 2 * packed + 2 * largest + encoder + 4096;
}

namespace {

uint32_t ShardCount(const ServiceOptions& options) {
  return std::clamp<uint32_t>(options.shards, 1, kMaxShards);
}

RegistryLimits LimitsOf(const ServiceOptions& options) {
  return {options.max_worlds, options.max_world_memory_bytes, options.max_client_worlds,
          options.max_client_world_memory_bytes, options.place_by_client};
}

}  // namespace

WorldService::WorldService(ServiceOptions options, StreamSink* sink)
    : options_(std::move(options)),
      sink_(sink),
      started_(Clock::now()),
      global_counters_(std::make_unique<Counters>()),
      registry_(LimitsOf(options_), static_cast<int>(ShardCount(options_))) {
  for (uint32_t i = 0; i < ShardCount(options_); ++i) shards_.push_back(std::make_unique<Shard>());
  if (options_.metrics) {
    metrics_ = std::make_unique<RequestMetrics>(static_cast<int>(ShardCount(options_)));
  }
}

WorldService::~WorldService() = default;

size_t WorldService::open_worlds() const { return registry_.open_worlds(); }

ServiceStats WorldService::stats() const {
  ServiceStats total;
  global_counters_->AddTo(total);
  for (const auto& shard : shards_) shard->counters.AddTo(total);
  return total;
}

ServiceStats WorldService::shard_stats(int shard) const {
  ServiceStats stats;
  shards_.at(static_cast<size_t>(shard))->counters.AddTo(stats);
  return stats;
}

void WorldService::NoteThread(int shard) {
  if (metrics_ != nullptr) metrics_->NoteThread(shard);
}

void WorldService::CountDropped(uint64_t n) { Bump(global_counters_->dropped, n); }
void WorldService::CountFailedHandshakes(uint64_t n) {
  Bump(global_counters_->handshakes_failed, n);
}

template <typename Reply>
void WorldService::Fail(Call& call, const ServiceError& failure, Reply& reply) {
  Bump(call.counters.errors);
  auto* error = reply.mutable_error();
  error->set_code(failure.code);
  error->set_message(failure.message);
}

void WorldService::Reject(ErrorCode code, const std::string& message,
                          pong::v1::Response& response) {
  response.Clear();
  Bump(global_counters_->requests);
  FailUnattributed({code, message}, response);
  if (metrics_ != nullptr) {
    metrics_->Started(0, RequestType::kUnparsed);
    metrics_->Handled(0, RequestType::kUnparsed, code, Clock::duration(-1));
  }
}

void WorldService::RefusePipelined(const void* data, size_t size, size_t queued_replies,
                                   uint64_t queued_bytes, uint64_t total_bytes,
                                   pong::v1::Response& response) {
  pong::v1::Request& request = ParseBuffer();
  const bool parsed =
      size <= options_.max_message_bytes && request.ParseFromArray(data, static_cast<int>(size));
  RefuseQueued(parsed ? &request : nullptr, queued_replies, queued_bytes, total_bytes, response);
}

void WorldService::RefusePipelined(const pong::v1::Request& request, size_t size,
                                   size_t queued_replies, uint64_t queued_bytes,
                                   uint64_t total_bytes, pong::v1::Response& response) {
  RefuseQueued(size <= options_.max_message_bytes ? &request : nullptr, queued_replies,
               queued_bytes, total_bytes, response);
}

void WorldService::RefuseQueued(const pong::v1::Request* request, size_t queued_replies,
                                uint64_t queued_bytes, uint64_t total_bytes,
                                pong::v1::Response& response) {
  response.Clear();
  Bump(global_counters_->requests);
  Bump(global_counters_->pipelining_rejected);
  RequestType type = RequestType::kUnparsed;
  if (request != nullptr) {
    response.set_request_id(request->request_id());
    type = TypeOf(*request);
  }
  FailUnattributed(
      {pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
       fmt::format("request not executed: this client already has {} replies ({} bytes) "
                   "queued unread and all clients {} bytes; the server's limits are {} "
                   "replies or {} bytes per client and {} bytes in all "
                   "(HandshakeReply.max_pipelined_requests, max_queued_bytes, "
                   "max_total_queued_bytes); read replies before sending more requests",
                   queued_replies, queued_bytes, total_bytes, options_.max_pipelined_requests,
                   options_.max_queued_bytes, options_.max_total_queued_bytes)},
      response);
  if (metrics_ != nullptr) {
    metrics_->Started(0, type);
    metrics_->Handled(0, type, pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED, Clock::duration(-1));
  }
}

void WorldService::RefuseRoutingId(pong::v1::Response& response) {
  response.Clear();
  Bump(global_counters_->requests);
  Bump(global_counters_->permission_denied);
  FailUnattributed(
      {pong::v1::ERROR_CODE_PERMISSION_DENIED,
       "request not executed: its routing id is in use by another client key on this CURVE "
       "server; connect with a routing id of your own (or none: ZeroMQ then picks one)"},
      response);
  if (metrics_ != nullptr) {
    metrics_->Started(0, RequestType::kUnparsed);
    metrics_->Handled(0, RequestType::kUnparsed, pong::v1::ERROR_CODE_PERMISSION_DENIED,
                      Clock::duration(-1));
  }
}

void WorldService::Prepare(pong::v1::Response& response) {
  if (response.has_batch()) {
    // Keep the previous batch reply's results for OnBatch to overwrite, so that a client
    // sending batches costs no allocation per item; any other reply replaces the batch.
    response.clear_request_id();
  } else {
    response.Clear();
  }
}

void WorldService::CountRequest(pong::v1::Response& response) {
  Prepare(response);
  Bump(global_counters_->requests);
}

void WorldService::FailUnattributed(const ServiceError& failure, pong::v1::Response& response) {
  const Caller nobody;
  Call call{nobody, *global_counters_};
  Fail(call, failure, response);
}

bool WorldService::FitsMessageLimit(size_t size, pong::v1::Response& response) {
  if (size <= options_.max_message_bytes) return true;
  FailUnattributed({pong::v1::ERROR_CODE_TOO_LARGE,
                    fmt::format("request of {} bytes is over this server's limit of {} bytes "
                                "(HandshakeReply.max_message_bytes); send smaller requests",
                                size, options_.max_message_bytes)},
                   response);
  return false;
}

bool WorldService::ParseRequest(const void* data, size_t size, pong::v1::Request& request,
                                pong::v1::Response& response) {
  CountRequest(response);
  if (!FitsMessageLimit(size, response)) return false;
  if (!request.ParseFromArray(data, static_cast<int>(size))) {
    FailUnattributed(
        {pong::v1::ERROR_CODE_MALFORMED,
         fmt::format("could not parse {} bytes as a pong.v1.Request (garbage or truncated "
                     "message); send a serialized pong.v1.Request as a single frame",
                     size)},
        response);
    return false;
  }
  return true;
}

void WorldService::CountUnparsed(Clock::time_point now, const pong::v1::Response& response) {
  if (metrics_ == nullptr) return;
  metrics_->Started(0, RequestType::kUnparsed);
  metrics_->Handled(0, RequestType::kUnparsed, ReplyCode(response), Clock::now() - now);
}

void WorldService::HandleBytes(const void* data, size_t size, Clock::time_point now,
                               const Caller& caller, pong::v1::Response& response) {
  pong::v1::Request& request = ParseBuffer();
  if (ParseRequest(data, size, request, response)) return Handle(request, now, caller, response);
  CountUnparsed(now, response);
}

void WorldService::HandleMessage(const pong::v1::Request& request, size_t size,
                                 Clock::time_point now, const Caller& caller,
                                 pong::v1::Response& response) {
  CountRequest(response);
  if (FitsMessageLimit(size, response)) return Handle(request, now, caller, response);
  CountUnparsed(now, response);
}

uint64_t WorldService::ShardMask(const pong::v1::Request& request) const {
  const auto bit = [this](uint64_t world_id) { return uint64_t{1} << ShardOf(world_id); };
  switch (request.kind_case()) {
    case pong::v1::Request::kReset:
    case pong::v1::Request::kStep:
    case pong::v1::Request::kCloseWorld:
    case pong::v1::Request::kGetGroundTruth:
      return bit(WorldOf(request));
    case pong::v1::Request::kBatch: {
      uint64_t mask = 0;
      for (const auto& item : request.batch().items()) mask |= bit(WorldOf(item));
      return mask;
    }
    default:
      return 0;
  }
}

void WorldService::Handle(const pong::v1::Request& request, Clock::time_point now,
                          const Caller& caller, pong::v1::Response& response) {
  if (metrics_ == nullptr) return Serve(request, now, caller, response);
  if (request.kind_case() == pong::v1::Request::kBatch) {
    // BeginBatch counts it started, and handled when it refuses it whole or it is empty.
    Serve(request, now, caller, response);
    if (!response.has_error() && request.batch().items_size() > 0) {
      FinishBatch(request, 0, now, response);
    }
    return;
  }
  const int slot = ShardOf(WorldOf(request));  // a request on no world: 0, the transport's
  const RequestType type = TypeOf(request);
  metrics_->Started(slot, type);
  Serve(request, now, caller, response);
  metrics_->Handled(slot, type, ReplyCode(response), Clock::now() - now);
}

void WorldService::FinishBatch(const pong::v1::Request& request, int shard, Clock::time_point now,
                               const pong::v1::Response& response) {
  if (metrics_ == nullptr || request.batch().items_size() == 0) return;
  metrics_->Handled(shard, RequestType::kBatch, ReplyCode(response), Clock::now() - now);
}

void WorldService::Serve(const pong::v1::Request& request, Clock::time_point now,
                         const Caller& caller, pong::v1::Response& response) {
  Call call{caller, *global_counters_};
  try {
    response.set_request_id(request.request_id());
    ServiceStatus status;
    switch (request.kind_case()) {
      case pong::v1::Request::kHandshake:
        status = OnHandshake(call, request.handshake(), response);
        break;
      case pong::v1::Request::kCreateWorld:
        status = OnCreate(call, request.create_world(), now, response);
        break;
      case pong::v1::Request::kListWorlds:
        status = OnList(call, request.list_worlds(), now, response);
        break;
      case pong::v1::Request::kReset:
      case pong::v1::Request::kStep:
      case pong::v1::Request::kCloseWorld:
      case pong::v1::Request::kGetGroundTruth:
        return HandleOnShard(request, now, caller, response);
      case pong::v1::Request::kBatch:
        if (!BeginBatch(request, caller, response)) return;
        for (uint64_t mask = ShardMask(request); mask != 0; mask &= mask - 1) {
          RunBatchShard(request, std::countr_zero(mask), now, caller, response);
        }
        return;
      case pong::v1::Request::KIND_NOT_SET:
        status = ServiceError{
            pong::v1::ERROR_CODE_UNKNOWN_REQUEST,
            "request has no kind this server knows (Request.kind unset or a newer field "
            "number); this server speaks pong.v1: handshake, create_world, reset, step, "
            "close_world, list_worlds, get_ground_truth, batch"};
        break;
    }
    if (status) Fail(call, *status, response);
  } catch (const std::exception& e) {
    // Nothing here is expected to throw (allocation failure aside); never let it out.
    response.Clear();
    response.set_request_id(request.request_id());
    Fail(call, {pong::v1::ERROR_CODE_INTERNAL, fmt::format("internal server error: {}", e.what())},
         response);
  }
}

void WorldService::HandleOnShard(const pong::v1::Request& request, Clock::time_point now,
                                 const Caller& caller, pong::v1::Response& response) {
  Shard& shard = *shards_[static_cast<size_t>(ShardOf(WorldOf(request)))];
  const p2p::MutexLock lock(shard.mutex);
  Call call{caller, shard.counters};
  ServiceStatus status;
  switch (request.kind_case()) {
    case pong::v1::Request::kReset:
      status = OnReset(shard, call, request.reset(), now, response);
      break;
    case pong::v1::Request::kStep:
      status = OnStep(shard, call, request.step(), now, response);
      break;
    case pong::v1::Request::kCloseWorld:
      status = OnClose(shard, call, request.close_world(), response);
      break;
    case pong::v1::Request::kGetGroundTruth:
      status = OnGroundTruth(shard, call, request.get_ground_truth(), response);
      break;
    default:
      return;
  }
  if (status) Fail(call, *status, response);
}

ServiceStatus WorldService::OnHandshake(Call& call, const pong::v1::Handshake& req,
                                        pong::v1::Response& response) {
  if (req.protocol_version() != pong::v1::PROTOCOL_VERSION_1) {
    return ServiceError{pong::v1::ERROR_CODE_VERSION_MISMATCH,
                        fmt::format("client protocol version {} is not supported: this server "
                                    "speaks version 1 (package pong.v1); use a pong.v1 client",
                                    static_cast<int>(req.protocol_version()))};
  }
  if (!req.client_name().empty()) spdlog::debug("handshake from '{}'", req.client_name());
  auto* reply = response.mutable_handshake();
  reply->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
  reply->set_server_name(options_.server_name);
  for (const char* cap : {"lockstep", "realtime", "stream", "batch", "scheduled_changes"}) {
    reply->add_capabilities(cap);
  }
  if (options_.ground_truth) reply->add_capabilities("ground_truth");
  reply->add_encodings(pong::v1::FRAME_ENCODING_PACKED_BITS);
  reply->add_encodings(pong::v1::FRAME_ENCODING_BYTES);
  reply->add_encodings(pong::v1::FRAME_ENCODING_ROW_RUNS);
  reply->add_encodings(pong::v1::FRAME_ENCODING_ROW_DELTA);
  reply->set_max_message_bytes(options_.max_message_bytes);
  reply->set_max_pipelined_requests(options_.max_pipelined_requests);
  reply->set_max_queued_bytes(options_.max_queued_bytes);
  reply->set_max_total_queued_bytes(options_.max_total_queued_bytes);
  reply->set_max_frame_pixels(options_.max_frame_pixels);
  reply->set_max_world_memory_bytes(options_.max_world_memory_bytes);
  reply->set_max_batch_items(options_.max_batch_items);
  reply->set_max_client_worlds(options_.max_client_worlds);
  reply->set_max_client_world_memory_bytes(options_.max_client_world_memory_bytes);
  reply->set_authenticated(call.caller.authenticated);
  reply->set_threads(static_cast<uint32_t>(shards_.size()));
  reply->set_heartbeat_interval_ms(static_cast<uint32_t>(options_.heartbeat_interval.count()));
  reply->set_disconnect_grace_ms(static_cast<uint32_t>(options_.disconnect_grace.count()));
  return std::nullopt;
}

struct WorldService::NewWorld {
  world::WorldConfig config;
  pong::v1::FrameEncoding encoding;
  double tick_rate_hz;
  Clock::duration period;  // zero for a lock-step world
  uint64_t memory_bytes;
};

ServiceStatus WorldService::OnCreate(Call& call, const pong::v1::CreateWorld& req,
                                     Clock::time_point now, pong::v1::Response& response) {
  auto world = ValidateCreate(req);
  if (!world.ok()) return std::move(world.error());
  NewWorld& w = world.value();
  // The limits, the quotas, the world's id and its share of the totals are decided by the
  // registry under its lock, so they hold exactly whatever the threads; the world then joins
  // its shard.
  auto placement =
      registry_.Admit(call.caller.client, w.memory_bytes, w.config.width, w.config.height);
  if (!placement.ok()) return std::move(placement.error());
  FillCreate(call, w, placement.value(), req.seed(), now, *response.mutable_create_world());
  return std::nullopt;
}

ServiceResult<WorldService::NewWorld> WorldService::ValidateCreate(
    const pong::v1::CreateWorld& req) const {
  auto encoding = req.encoding();
  if (encoding == pong::v1::FRAME_ENCODING_UNSPECIFIED) {
    encoding = pong::v1::FRAME_ENCODING_PACKED_BITS;
  }
  if (encoding != pong::v1::FRAME_ENCODING_PACKED_BITS &&
      encoding != pong::v1::FRAME_ENCODING_BYTES && encoding != pong::v1::FRAME_ENCODING_ROW_RUNS &&
      encoding != pong::v1::FRAME_ENCODING_ROW_DELTA) {
    return ServiceError{pong::v1::ERROR_CODE_INVALID_ARGUMENT,
                        fmt::format("frame encoding {} is not supported; use "
                                    "FRAME_ENCODING_PACKED_BITS (1), FRAME_ENCODING_BYTES (2), "
                                    "FRAME_ENCODING_ROW_RUNS (3) or FRAME_ENCODING_ROW_DELTA (4)",
                                    static_cast<int>(encoding))};
  }
  const double rate = req.tick_rate_hz();
  if (!(rate == 0 || (rate >= options_.min_tick_rate_hz && rate <= options_.max_tick_rate_hz))) {
    return ServiceError{
        pong::v1::ERROR_CODE_INVALID_ARGUMENT,
        fmt::format("tick_rate_hz {} is out of range; use 0 (lock-step) or a real-time rate "
                    "in [{}, {}] steps per second (a tick period of {} s to {} s)",
                    rate, options_.min_tick_rate_hz, options_.max_tick_rate_hz,
                    1.0 / options_.max_tick_rate_hz, 1.0 / options_.min_tick_rate_hz)};
  }
  // A real-time world's Step answers with its latest frame, whichever frames its client saw:
  // there is no previous reply frame to send a delta against.
  if (encoding == pong::v1::FRAME_ENCODING_ROW_DELTA && rate > 0) {
    return ServiceError{pong::v1::ERROR_CODE_INVALID_ARGUMENT,
                        "FRAME_ENCODING_ROW_DELTA needs a lock-step world (tick_rate_hz 0); use "
                        "FRAME_ENCODING_ROW_RUNS for a real-time one"};
  }
  // The range check above keeps the period within [1 ms, 1000 s] by default, far inside the
  // clock's range; the floor of one clock tick is a second guard against a zero period.
  const Clock::duration period =
      rate > 0 ? std::max(Clock::duration(1), std::chrono::duration_cast<Clock::duration>(
                                                  std::chrono::duration<double>(1.0 / rate)))
               : Clock::duration::zero();
  auto config = ConfigFromProto(req.config());
  if (!config.ok()) return ServiceError::From(config.status());
  const uint64_t pixels = static_cast<uint64_t>(config->width) * config->height;
  if (pixels > options_.max_frame_pixels) {
    return ServiceError{
        pong::v1::ERROR_CODE_INVALID_ARGUMENT,
        fmt::format("a {} x {} frame has {} pixels, over this server's max_frame_pixels of "
                    "{} (HandshakeReply.max_frame_pixels, pong-server --max-frame-pixels); "
                    "ask for a smaller width or height",
                    config->width, config->height, pixels, options_.max_frame_pixels)};
  }
  if (auto valid = config->Validate(); !valid.ok()) return ServiceError::From(valid);
  const uint64_t memory = WorldMemoryBytes(config->width, config->height, encoding);
  return NewWorld{*config, encoding, rate, period, memory};
}

void WorldService::FillCreate(Call& call, NewWorld& w, const Placement& placement, uint64_t seed,
                              Clock::time_point now, pong::v1::CreateWorldReply& reply) {
  const uint64_t id = placement.id;
  // ValidateCreate validated the config, so the world is built.
  auto hosted =
      std::make_unique<Hosted>(Hosted{id,
                                      call.caller.client,
                                      Topic(id),
                                      std::move(world::World::Create(w.config, seed)).value(),
                                      w.encoding,
                                      {},
                                      w.tick_rate_hz,
                                      w.period,
                                      w.memory_bytes,
                                      now,
                                      now,
                                      world::Action::kSteady,
                                      {},
                                      0});
  if (w.tick_rate_hz > 0) {
    // A real-time world runs from creation on: start its first episode now.
    hosted->world.Reset();
    FillObservation(id, hosted->world, hosted->world.Render(), w.encoding, hosted->row_runs,
                    hosted->frames_sent, /*key=*/true, 0, hosted->observation);
  }
  Bump(call.counters.worlds_created);
  spdlog::debug("world {} created (seed {}, {}) in shard {}, {} open", id, seed,
                w.tick_rate_hz > 0 ? fmt::format("real time {} Hz", w.tick_rate_hz) : "lock-step",
                placement.shard, placement.open_worlds);

  auto* spec = reply.mutable_spec();
  spec->set_world_id(id);
  *spec->mutable_config() = ConfigToProto(w.config);
  spec->set_width(static_cast<uint32_t>(w.config.width));
  spec->set_height(static_cast<uint32_t>(w.config.height));
  spec->set_encoding(w.encoding);
  for (auto a : {world::Action::kUp, world::Action::kDown, world::Action::kSteady}) {
    spec->add_actions(ActionToProto(a));
  }
  spec->set_reward_min(-1);
  // Two pucks can both hit a paddle in one step.
  const bool two_pucks =
      std::any_of(w.config.changes.begin(), w.config.changes.end(),
                  [](const auto& change) { return change.kind == world::ChangeKind::kSecondPuck; });
  spec->set_reward_max(two_pucks ? 2 : 1);
  spec->set_max_steps(static_cast<uint32_t>(w.config.max_steps));
  spec->set_tick_rate_hz(w.tick_rate_hz);
  spec->set_stream_topic(hosted->topic);
  Shard& home = *shards_[static_cast<size_t>(placement.shard)];
  const p2p::MutexLock lock(home.mutex);
  home.worlds.emplace(id, std::move(hosted));
  const p2p::MutexLock frames(home.frames_mutex);
  home.frames.emplace(id, FrameShape{static_cast<uint32_t>(w.config.width),
                                     static_cast<uint32_t>(w.config.height), w.encoding});
}

ServiceResult<WorldService::Hosted*> WorldService::Find(Shard& shard, Call& call,
                                                        uint64_t world_id) {
  auto it = shard.worlds.find(world_id);
  if (it == shard.worlds.end()) {
    return ServiceError{pong::v1::ERROR_CODE_NOT_FOUND,
                        fmt::format("world {} is not open on this server (never created, closed, "
                                    "or reaped after the idle timeout); {}",
                                    world_id, kWorldHint)};
  }
  if (it->second->owner != call.caller.client) {
    Bump(call.counters.permission_denied);
    return ServiceError{
        pong::v1::ERROR_CODE_PERMISSION_DENIED,
        fmt::format("world {} belongs to another client: only the client that created it "
                    "may reset, step or close it or read its ground truth (anyone may "
                    "watch its frames on the stream, topic world/{}/); create a world of "
                    "your own with CreateWorld",
                    world_id, world_id)};
  }
  return it->second.get();
}

WorldService::WorldMap::iterator WorldService::Remove(Shard& shard, WorldMap::iterator it) {
  const Hosted& h = *it->second;
  registry_.Release(h.owner, ShardOf(h.id), h.memory_bytes);
  {
    const p2p::MutexLock frames(shard.frames_mutex);
    shard.frames.erase(h.id);
  }
  return shard.worlds.erase(it);
}

template <typename Reply>
ServiceStatus WorldService::OnReset(Shard& shard, Call& call, const pong::v1::Reset& req,
                                    Clock::time_point now, Reply& response) {
  auto found = Find(shard, call, req.world_id());
  if (!found.ok()) return std::move(found.error());
  Hosted* h = found.value();
  h->last_touch = now;
  if (req.has_seed()) {
    h->world.Reset(req.seed());
  } else {
    h->world.Reset();
  }
  if (h->tick_rate_hz > 0) h->next_tick = now;
  FillObservation(h->id, h->world, h->world.Render(), h->encoding, h->row_runs, h->frames_sent,
                  /*key=*/true, 0, h->observation);
  *response.mutable_observation() = h->observation;
  Publish(call.counters, *h, h->observation, pong::v1::ACTION_UNSPECIFIED);
  return std::nullopt;
}

template <typename Reply>
ServiceStatus WorldService::OnStep(Shard& shard, Call& call, const pong::v1::Step& req,
                                   Clock::time_point now, Reply& response) {
  auto found = Find(shard, call, req.world_id());
  if (!found.ok()) return std::move(found.error());
  Hosted* h = found.value();
  h->last_touch = now;
  auto action = ActionFromProto(req.action());
  if (!action.ok()) return ServiceError::From(action.status());
  if (h->tick_rate_hz > 0) {
    // Real time: the clock advances the world; the latest action wins.
    h->latest_action = *action;
    *response.mutable_observation() = h->observation;
    return std::nullopt;
  }
  if (!h->world.started()) {
    return ServiceError{
        pong::v1::ERROR_CODE_FAILED_PRECONDITION,
        fmt::format("world {} has no episode in progress; send Reset first", h->id)};
  }
  if (h->world.episode_over()) {
    const auto& s = h->world.state();
    return ServiceError{
        pong::v1::ERROR_CODE_FAILED_PRECONDITION,
        fmt::format("episode {} of world {} is over ({} at step {}); send Reset to start "
                    "the next episode",
                    s.episode, h->id, s.terminated ? "terminated" : "truncated", s.step)};
  }
  const world::StepOutcome out = h->world.Step(*action);
  Bump(call.counters.steps);
  FillObservation(h->id, h->world, h->world.Render(), h->encoding, h->row_runs, h->frames_sent,
                  req.full_frame(), out.reward, *response.mutable_observation());
  Publish(call.counters, *h, response.observation(), req.action());
  return std::nullopt;
}

uint64_t WorldService::BatchReplyBound(const pong::v1::Batch& req) const {
  uint64_t bound = kBatchItemOverheadBytes * static_cast<uint64_t>(req.items_size());
  uint64_t mask = 0;
  for (const auto& item : req.items()) mask |= uint64_t{1} << ShardOf(WorldOf(item));
  // Each shard's frames are locked once, for all the items on its worlds.
  for (; mask != 0; mask &= mask - 1) {
    const int index = std::countr_zero(mask);
    const Shard& shard = *shards_[static_cast<size_t>(index)];
    const p2p::MutexLock lock(shard.frames_mutex);
    for (const auto& item : req.items()) {
      const uint64_t id = WorldOf(item);
      if (ShardOf(id) != index) continue;
      if (const auto it = shard.frames.find(id); it != shard.frames.end()) {
        bound += MaxEncodedFrameBytes(it->second.width, it->second.height, it->second.encoding);
      }
    }
  }
  return bound;
}

uint64_t WorldService::FrameBound(uint64_t world_id, bool packed) const {
  const Shard& shard = *shards_[static_cast<size_t>(ShardOf(world_id))];
  const p2p::MutexLock lock(shard.frames_mutex);
  const auto it = shard.frames.find(world_id);
  if (it == shard.frames.end()) return 0;
  const FrameShape& frame = it->second;
  return MaxEncodedFrameBytes(frame.width, frame.height,
                              packed ? pong::v1::FRAME_ENCODING_PACKED_BITS : frame.encoding);
}

uint64_t WorldService::ReplyBound(const pong::v1::Request& request, size_t request_bytes) const {
  switch (request.kind_case()) {
    case pong::v1::Request::kReset:
    case pong::v1::Request::kStep:
      return kReplyOverheadBytes + FrameBound(WorldOf(request), /*packed=*/false);
    case pong::v1::Request::kGetGroundTruth:
      return kReplyOverheadBytes + FrameBound(WorldOf(request), /*packed=*/true);
    case pong::v1::Request::kBatch:
      return std::min(options_.max_queued_bytes,
                      kReplyOverheadBytes + BatchReplyBound(request.batch()));
    case pong::v1::Request::kListWorlds:
      return kReplyOverheadBytes + kListEntryBytes * open_worlds();
    default:
      return kReplyOverheadBytes + request_bytes;
  }
}

bool WorldService::BeginBatch(const pong::v1::Request& request, const Caller& caller,
                              pong::v1::Response& response) {
  Call call{caller, *global_counters_};
  response.set_request_id(request.request_id());
  const pong::v1::Batch& req = request.batch();
  const int items = req.items_size();
  if (metrics_ != nullptr) metrics_->Started(0, RequestType::kBatch);
  // A batch refused whole, or an empty one, is done here: counted handled, untimed (a server
  // running the shards apart answers it at once).
  const auto answered = [this](const pong::v1::Response& reply) {
    if (metrics_ != nullptr) {
      metrics_->Handled(0, RequestType::kBatch, ReplyCode(reply), Clock::duration(-1));
    }
    return false;
  };
  if (static_cast<uint64_t>(items) > options_.max_batch_items) {
    Fail(call,
         {pong::v1::ERROR_CODE_INVALID_ARGUMENT,
          fmt::format("batch of {} items is over this server's limit of {} "
                      "(HandshakeReply.max_batch_items, pong-server --max-batch-items); "
                      "nothing was run: split it into smaller batches",
                      items, options_.max_batch_items)},
         response);
    return answered(response);
  }
  if (const uint64_t bound = BatchReplyBound(req); bound > options_.max_queued_bytes) {
    Fail(call,
         {pong::v1::ERROR_CODE_TOO_LARGE,
          fmt::format("the reply to this batch of {} items could take {} bytes, over this "
                      "server's limit of {} bytes for one client's replies "
                      "(HandshakeReply.max_queued_bytes); nothing was run: send fewer items "
                      "per batch",
                      items, bound, options_.max_queued_bytes)},
         response);
    return answered(response);
  }
  // The previous batch reply's results are overwritten in place (Prepare keeps them), so
  // their observations and frame buffers are reused.
  auto* results = response.mutable_batch()->mutable_results();
  while (results->size() > items) results->RemoveLast();
  while (results->size() < items) results->Add();
  if (items == 0) answered(response);
  return true;
}

void WorldService::RunBatchShard(const pong::v1::Request& request, int shard_index,
                                 Clock::time_point now, const Caller& caller,
                                 pong::v1::Response& response) {
  Shard& shard = *shards_[static_cast<size_t>(shard_index)];
  const p2p::MutexLock lock(shard.mutex);
  Call call{caller, shard.counters};
  const pong::v1::Batch& req = request.batch();
  auto* results = response.mutable_batch()->mutable_results();
  for (int i = 0; i < req.items_size(); ++i) {
    const auto& item = req.items(i);
    if (ShardOf(WorldOf(item)) != shard_index) continue;
    pong::v1::BatchResult& result = (*results)[i];
    try {
      ServiceStatus status;
      switch (item.kind_case()) {
        case pong::v1::BatchItem::kReset:
          status = OnReset(shard, call, item.reset(), now, result);
          break;
        case pong::v1::BatchItem::kStep:
          status = OnStep(shard, call, item.step(), now, result);
          break;
        case pong::v1::BatchItem::KIND_NOT_SET:
          status = ServiceError{
              pong::v1::ERROR_CODE_UNKNOWN_REQUEST,
              fmt::format("batch item {} has no kind this server knows (BatchItem.kind "
                          "unset or a newer field number); an item is a reset or a step",
                          i)};
          break;
      }
      if (status) Fail(call, *status, result);
    } catch (const std::exception& e) {
      result.Clear();
      Fail(call,
           {pong::v1::ERROR_CODE_INTERNAL, fmt::format("internal server error: {}", e.what())},
           result);
    }
  }
}

Clock::time_point WorldService::Tick(Clock::time_point now) {
  auto next = Clock::time_point::max();
  for (int shard = 0; shard < shards(); ++shard) next = std::min(next, TickShard(shard, now));
  return next;
}

Clock::time_point WorldService::TickShard(int shard_index, Clock::time_point now) {
  Shard& shard = *shards_[static_cast<size_t>(shard_index)];
  const p2p::MutexLock lock(shard.mutex);
  auto next = Clock::time_point::max();
  for (auto& [id, h] : shard.worlds) {
    if (h->tick_rate_hz <= 0) continue;
    const Clock::duration period = h->period;
    // Catch up at most a few ticks after a stall, rather than bursting; then the schedule
    // restarts from now, so a world ticks at most kMaxCatchUpTicks times per call.
    int budget = kMaxCatchUpTicks;
    while (h->next_tick <= now && budget-- > 0) {
      if (h->world.episode_over()) h->world.Reset();
      const world::StepOutcome out = h->world.Step(h->latest_action);
      Bump(shard.counters.steps);
      FillObservation(id, h->world, h->world.Render(), h->encoding, h->row_runs, h->frames_sent,
                      /*key=*/true, out.reward, h->observation);
      Publish(shard.counters, *h, h->observation, ActionToProto(h->latest_action));
      h->next_tick += period;
    }
    if (h->next_tick <= now) h->next_tick = now + period;
    next = std::min(next, h->next_tick);
  }
  return next;
}

void WorldService::Publish(Counters& counters, const Hosted& h,
                           const pong::v1::Observation& observation, int wire_action) {
  if (sink_ == nullptr || !sink_->Wants(h.topic)) return;
  thread_local pong::v1::StreamFrame frame;
  *frame.mutable_observation() = observation;
  if (h.encoding == pong::v1::FRAME_ENCODING_ROW_DELTA) {
    // Spectators join at any time and hold no base: the stream carries the frame whole
    // (the reply's, its encoder's base), in ROW_RUNS, with no number.
    EncodeFrame(h.row_runs.base(), pong::v1::FRAME_ENCODING_ROW_RUNS,
                *frame.mutable_observation()->mutable_frame());
  }
  frame.set_action(static_cast<pong::v1::Action>(wire_action));
  sink_->Publish(h.topic, frame);
  Bump(counters.frames_published);
}

ServiceStatus WorldService::OnClose(Shard& shard, Call& call, const pong::v1::CloseWorld& req,
                                    pong::v1::Response& response) {
  if (auto found = Find(shard, call, req.world_id()); !found.ok()) return std::move(found.error());
  Remove(shard, shard.worlds.find(req.world_id()));
  Bump(call.counters.worlds_closed);
  spdlog::debug("world {} closed", req.world_id());
  response.mutable_close_world()->set_world_id(req.world_id());
  return std::nullopt;
}

template <typename Condemned>
size_t WorldService::Reap(Shard& shard, Condemned condemned) {
  size_t reaped = 0;
  for (auto it = shard.worlds.begin(); it != shard.worlds.end();) {
    if (condemned(*it->second)) {
      it = Remove(shard, it);
      ++reaped;
    } else {
      ++it;
    }
  }
  Bump(shard.counters.worlds_reaped, reaped);
  return reaped;
}

size_t WorldService::ReapIdle(Clock::time_point now) {
  size_t reaped = 0;
  for (int shard = 0; shard < shards(); ++shard) reaped += ReapIdleShard(shard, now);
  return reaped;
}

size_t WorldService::ReapIdleShard(int shard_index, Clock::time_point now) {
  if (options_.idle_timeout.count() == 0) return 0;
  Shard& shard = *shards_[static_cast<size_t>(shard_index)];
  const p2p::MutexLock lock(shard.mutex);
  return Reap(shard, [&](const Hosted& h) {
    if (now - h.last_touch <= options_.idle_timeout) return false;
    spdlog::info("world {} reaped after {} s idle", h.id,
                 std::chrono::duration<double>(options_.idle_timeout).count());
    return true;
  });
}

size_t WorldService::CloseWorldsOf(const std::string& client) {
  size_t closed = 0;
  for (auto& shard : shards_) {
    const p2p::MutexLock lock(shard->mutex);
    const size_t reaped = Reap(*shard, [&](const Hosted& h) { return h.owner == client; });
    Bump(shard->counters.worlds_disconnected, reaped);
    closed += reaped;
  }
  return closed;
}

ServiceStatus WorldService::OnList(Call& call, const pong::v1::ListWorlds& req,
                                   Clock::time_point now, pong::v1::Response& response) {
  if (req.all_clients() && !call.caller.may_list_all) {
    return ServiceError{pong::v1::ERROR_CODE_PERMISSION_DENIED,
                        "ListWorlds.all_clients is for operators: on a CURVE server only the "
                        "keys of pong-server --operator-keys may list every client's worlds; "
                        "ask without all_clients to list your own"};
  }
  auto* reply = response.mutable_list_worlds();
  for (auto& shard : shards_) {
    const p2p::MutexLock lock(shard->mutex);
    for (const auto& [id, h] : shard->worlds) {
      const bool owned = h->owner == call.caller.client;
      if (!owned && !req.all_clients()) continue;
      auto* w = reply->add_worlds();
      w->set_owned(owned);
      w->set_world_id(id);
      w->set_episode(static_cast<uint32_t>(h->world.state().episode));
      w->set_step(static_cast<uint32_t>(h->world.state().step));
      w->set_tick_rate_hz(h->tick_rate_hz);
      w->set_idle_seconds(std::chrono::duration<double>(now - h->last_touch).count());
    }
  }
  if (shards_.size() > 1) {
    std::sort(reply->mutable_worlds()->begin(), reply->mutable_worlds()->end(),
              [](const auto& a, const auto& b) { return a.world_id() < b.world_id(); });
  }
  const ServiceStats st = stats();
  reply->set_requests(st.requests);
  reply->set_errors(st.errors);
  reply->set_dropped(st.dropped);
  reply->set_steps(st.steps);
  reply->set_worlds_created(st.worlds_created);
  reply->set_worlds_reaped(st.worlds_reaped);
  reply->set_uptime_seconds(std::chrono::duration<double>(now - started_).count());
  reply->set_pipelining_rejected(st.pipelining_rejected);
  reply->set_permission_denied(st.permission_denied);
  reply->set_handshakes_failed(st.handshakes_failed);
  const MemoryUse memory = registry_.memory(call.caller.client);
  reply->set_world_memory_bytes(memory.server_bytes);
  reply->set_client_world_memory_bytes(memory.client_bytes);
  return std::nullopt;
}

ServiceStatus WorldService::OnGroundTruth(Shard& shard, Call& call,
                                          const pong::v1::GetGroundTruth& req,
                                          pong::v1::Response& response) {
  if (!options_.ground_truth) {
    return ServiceError{pong::v1::ERROR_CODE_PERMISSION_DENIED,
                        "ground truth is off on this server; start pong-server with "
                        "--ground-truth (for tests and tools only)"};
  }
  auto found = Find(shard, call, req.world_id());
  if (!found.ok()) return std::move(found.error());
  const Hosted* h = found.value();
  const auto& s = h->world.state();
  const auto& c = h->world.config();
  auto* gt = response.mutable_ground_truth();
  gt->set_world_id(h->id);
  gt->set_puck_x(s.puck_x);
  gt->set_puck_y(s.puck_y);
  gt->set_puck_vx(s.puck_vx);
  gt->set_puck_vy(s.puck_vy);
  gt->set_paddle_y(s.paddle_y);
  gt->set_left_paddle_x(c.left_paddle_x());
  gt->set_right_paddle_x(c.right_paddle_x());
  gt->set_episode(static_cast<uint32_t>(s.episode));
  gt->set_step(static_cast<uint32_t>(s.step));
  p2p::BitFrame background;
  h->world.RenderBackground(background);
  EncodeFrame(background, pong::v1::FRAME_ENCODING_PACKED_BITS, *gt->mutable_background());
  for (const world::ObjectTruth& o : h->world.Objects()) {
    pong::v1::TrueObject* wire = gt->add_objects();
    wire->set_name(o.name);
    wire->set_x(o.x);
    wire->set_y(o.y);
    wire->set_width(static_cast<uint32_t>(o.width));
    wire->set_height(static_cast<uint32_t>(o.height));
    wire->set_vx(o.vx);
    wire->set_vy(o.vy);
  }
  return std::nullopt;
}

}  // namespace pong::server
