#include "server/world_service.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "common/bit_frame.h"
#include "pong/v1/error_codes.h"
#include "server/codec.h"
#include "server/world/world.h"

namespace pong::server {

using pong::v1::ErrorCode;

struct WorldService::Hosted {
  uint64_t id;
  std::string owner;  // Caller::client of the client that created it
  std::string topic;  // its stream topic, "world/<id>/"
  world::World world;
  p2p::BitFrame frame;
  pong::v1::FrameEncoding encoding;
  double tick_rate_hz;
  Clock::duration period;  // between two real-time ticks; zero for a lock-step world
  uint64_t memory_bytes;   // WorldMemoryBytes, counted against the server's budget
  Clock::time_point last_touch;
  Clock::time_point next_tick;
  world::Action latest_action = world::Action::kSteady;
  // The latest observation of a real-time world (it answers Step at any time); for a
  // lock-step world, the one after its last Reset.
  pong::v1::Observation observation;
};

namespace {

// The most ticks one world takes in one Tick() call, however far behind its schedule it is.
constexpr int kMaxCatchUpTicks = 4;

constexpr const char* kWorldHint =
    "create one with CreateWorld, or ListWorlds to see the open ones";

// Fills an Observation from the hosted world's current state and frame.
void FillObservation(uint64_t id, const world::World& w, const p2p::BitFrame& frame,
                     pong::v1::FrameEncoding encoding, double reward, pong::v1::Observation& o) {
  o.set_world_id(id);
  EncodeFrame(frame, encoding, *o.mutable_frame());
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
  return 2 * packed + 2 * MaxEncodedFrameBytes(width, height, encoding) + 4096;
}

WorldService::WorldService(ServiceOptions options, StreamSink* sink)
    : options_(std::move(options)), sink_(sink), started_(Clock::now()) {}

WorldService::~WorldService() = default;

size_t WorldService::open_worlds() const { return worlds_.size(); }

template <typename Reply>
void WorldService::SetError(ErrorCode code, const std::string& message, Reply& reply) {
  ++stats_.errors;
  auto* error = reply.mutable_error();
  error->set_code(code);
  error->set_message(message);
}

void WorldService::Reject(ErrorCode code, const std::string& message,
                          pong::v1::Response& response) {
  response.Clear();
  ++stats_.requests;
  SetError(code, message, response);
}

void WorldService::RefusePipelined(const void* data, size_t size, size_t queued_replies,
                                   uint64_t queued_bytes, pong::v1::Response& response) {
  response.Clear();
  ++stats_.requests;
  ++stats_.pipelining_rejected;
  if (size <= options_.max_message_bytes && request_.ParseFromArray(data, static_cast<int>(size))) {
    response.set_request_id(request_.request_id());
  }
  SetError(pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
           fmt::format("request not executed: this client already has {} replies ({} bytes) "
                       "queued unread, the server's limit is {} replies or {} bytes "
                       "(HandshakeReply.max_pipelined_requests, max_queued_bytes); read replies "
                       "before sending more requests",
                       queued_replies, queued_bytes, options_.max_pipelined_requests,
                       options_.max_queued_bytes),
           response);
}

void WorldService::HandleBytes(const void* data, size_t size, Clock::time_point now,
                               const Caller& caller, pong::v1::Response& response) {
  if (response.has_batch()) {
    // Keep the previous batch reply's results for OnBatch to overwrite, so that a client
    // sending batches costs no allocation per item; any other reply replaces the batch.
    response.clear_request_id();
  } else {
    response.Clear();
  }
  ++stats_.requests;
  if (size > options_.max_message_bytes) {
    SetError(pong::v1::ERROR_CODE_TOO_LARGE,
             fmt::format("request of {} bytes is over this server's limit of {} bytes "
                         "(HandshakeReply.max_message_bytes); send smaller requests",
                         size, options_.max_message_bytes),
             response);
    return;
  }
  if (!request_.ParseFromArray(data, static_cast<int>(size))) {
    SetError(pong::v1::ERROR_CODE_MALFORMED,
             fmt::format("could not parse {} bytes as a pong.v1.Request (garbage or truncated "
                         "message); send a serialized pong.v1.Request as a single frame",
                         size),
             response);
    return;
  }
  try {
    Handle(request_, now, caller, response);
  } catch (const std::exception& e) {
    // Nothing in Handle is expected to throw (allocation failure aside); never let it out.
    response.Clear();
    response.set_request_id(request_.request_id());
    SetError(pong::v1::ERROR_CODE_INTERNAL, fmt::format("internal server error: {}", e.what()),
             response);
  }
}

void WorldService::Handle(const pong::v1::Request& request, Clock::time_point now,
                          const Caller& caller, pong::v1::Response& response) {
  caller_ = &caller;
  response.set_request_id(request.request_id());
  switch (request.kind_case()) {
    case pong::v1::Request::kHandshake:
      return OnHandshake(request.handshake(), response);
    case pong::v1::Request::kCreateWorld:
      return OnCreate(request.create_world(), now, response);
    case pong::v1::Request::kReset:
      return OnReset(request.reset(), now, response);
    case pong::v1::Request::kStep:
      return OnStep(request.step(), now, response);
    case pong::v1::Request::kCloseWorld:
      return OnClose(request.close_world(), response);
    case pong::v1::Request::kListWorlds:
      return OnList(request.list_worlds(), now, response);
    case pong::v1::Request::kGetGroundTruth:
      return OnGroundTruth(request.get_ground_truth(), response);
    case pong::v1::Request::kBatch:
      return OnBatch(request.batch(), now, response);
    case pong::v1::Request::KIND_NOT_SET:
      break;
  }
  SetError(pong::v1::ERROR_CODE_UNKNOWN_REQUEST,
           "request has no kind this server knows (Request.kind unset or a newer field "
           "number); this server speaks pong.v1: handshake, create_world, reset, step, "
           "close_world, list_worlds, get_ground_truth, batch",
           response);
}

void WorldService::OnHandshake(const pong::v1::Handshake& req, pong::v1::Response& response) {
  if (req.protocol_version() != pong::v1::PROTOCOL_VERSION_1) {
    SetError(pong::v1::ERROR_CODE_VERSION_MISMATCH,
             fmt::format("client protocol version {} is not supported: this server speaks "
                         "version 1 (package pong.v1); use a pong.v1 client",
                         static_cast<int>(req.protocol_version())),
             response);
    return;
  }
  if (!req.client_name().empty()) spdlog::debug("handshake from '{}'", req.client_name());
  auto* reply = response.mutable_handshake();
  reply->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
  reply->set_server_name(options_.server_name);
  for (const char* cap : {"lockstep", "realtime", "stream", "batch"}) reply->add_capabilities(cap);
  if (options_.ground_truth) reply->add_capabilities("ground_truth");
  reply->add_encodings(pong::v1::FRAME_ENCODING_PACKED_BITS);
  reply->add_encodings(pong::v1::FRAME_ENCODING_BYTES);
  reply->add_encodings(pong::v1::FRAME_ENCODING_ROW_RUNS);
  reply->set_max_message_bytes(options_.max_message_bytes);
  reply->set_max_pipelined_requests(options_.max_pipelined_requests);
  reply->set_max_queued_bytes(options_.max_queued_bytes);
  reply->set_max_frame_pixels(options_.max_frame_pixels);
  reply->set_max_world_memory_bytes(options_.max_world_memory_bytes);
  reply->set_max_batch_items(options_.max_batch_items);
  reply->set_max_client_worlds(options_.max_client_worlds);
  reply->set_max_client_world_memory_bytes(options_.max_client_world_memory_bytes);
  reply->set_authenticated(caller_->authenticated);
}

void WorldService::OnCreate(const pong::v1::CreateWorld& req, Clock::time_point now,
                            pong::v1::Response& response) {
  if (worlds_.size() >= options_.max_worlds) {
    SetError(pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
             fmt::format("this server already hosts {} worlds (its --max-worlds); close some "
                         "with CloseWorld",
                         worlds_.size()),
             response);
    return;
  }
  auto encoding = req.encoding();
  if (encoding == pong::v1::FRAME_ENCODING_UNSPECIFIED) {
    encoding = pong::v1::FRAME_ENCODING_PACKED_BITS;
  }
  if (encoding != pong::v1::FRAME_ENCODING_PACKED_BITS &&
      encoding != pong::v1::FRAME_ENCODING_BYTES && encoding != pong::v1::FRAME_ENCODING_ROW_RUNS) {
    SetError(pong::v1::ERROR_CODE_INVALID_ARGUMENT,
             fmt::format("frame encoding {} is not supported; use FRAME_ENCODING_PACKED_BITS "
                         "(1), FRAME_ENCODING_BYTES (2) or FRAME_ENCODING_ROW_RUNS (3)",
                         static_cast<int>(encoding)),
             response);
    return;
  }
  const double rate = req.tick_rate_hz();
  if (!(rate == 0 || (rate >= options_.min_tick_rate_hz && rate <= options_.max_tick_rate_hz))) {
    SetError(pong::v1::ERROR_CODE_INVALID_ARGUMENT,
             fmt::format("tick_rate_hz {} is out of range; use 0 (lock-step) or a real-time rate "
                         "in [{}, {}] steps per second (a tick period of {} s to {} s)",
                         rate, options_.min_tick_rate_hz, options_.max_tick_rate_hz,
                         1.0 / options_.max_tick_rate_hz, 1.0 / options_.min_tick_rate_hz),
             response);
    return;
  }
  // The range check above keeps the period within [1 ms, 1000 s] by default, far inside the
  // clock's range; the floor of one clock tick is a second guard against a zero period.
  const Clock::duration period =
      rate > 0 ? std::max(Clock::duration(1), std::chrono::duration_cast<Clock::duration>(
                                                  std::chrono::duration<double>(1.0 / rate)))
               : Clock::duration::zero();
  auto config = ConfigFromProto(req.config());
  if (!config.ok()) {
    SetError(pong::v1::ErrorCodeFromStatusCode(config.status().code()), config.status().message(),
             response);
    return;
  }
  const uint64_t pixels = static_cast<uint64_t>(config->width) * config->height;
  if (pixels > options_.max_frame_pixels) {
    SetError(pong::v1::ERROR_CODE_INVALID_ARGUMENT,
             fmt::format("a {} x {} frame has {} pixels, over this server's max_frame_pixels of "
                         "{} (HandshakeReply.max_frame_pixels, pong-server --max-frame-pixels); "
                         "ask for a smaller width or height",
                         config->width, config->height, pixels, options_.max_frame_pixels),
             response);
    return;
  }
  const uint64_t memory = WorldMemoryBytes(config->width, config->height, encoding);
  if (world_memory_bytes_ + memory > options_.max_world_memory_bytes) {
    SetError(pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
             fmt::format("a {} x {} world in this encoding needs about {} bytes, but the {} open "
                         "worlds already hold {} of this server's {} bytes "
                         "(HandshakeReply.max_world_memory_bytes, pong-server "
                         "--max-world-memory); close worlds with CloseWorld, or use a smaller "
                         "frame or FRAME_ENCODING_PACKED_BITS",
                         config->width, config->height, memory, worlds_.size(), world_memory_bytes_,
                         options_.max_world_memory_bytes),
             response);
    return;
  }
  const auto usage = usage_.find(caller_->client);
  const ClientUsage used = usage == usage_.end() ? ClientUsage{} : usage->second;
  if (used.worlds >= options_.max_client_worlds) {
    SetError(pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
             fmt::format("this client already has {} worlds open, its quota "
                         "(HandshakeReply.max_client_worlds, pong-server --max-client-worlds); "
                         "close some with CloseWorld",
                         used.worlds),
             response);
    return;
  }
  if (used.memory_bytes + memory > options_.max_client_world_memory_bytes) {
    SetError(pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
             fmt::format("a {} x {} world in this encoding needs about {} bytes, but this "
                         "client's {} worlds already hold {} of its quota of {} bytes "
                         "(HandshakeReply.max_client_world_memory_bytes, pong-server "
                         "--max-client-world-memory); close worlds with CloseWorld, or use a "
                         "smaller frame or FRAME_ENCODING_PACKED_BITS",
                         config->width, config->height, memory, used.worlds, used.memory_bytes,
                         options_.max_client_world_memory_bytes),
             response);
    return;
  }
  auto created = world::World::Create(*config, req.seed());
  if (!created.ok()) {
    SetError(pong::v1::ErrorCodeFromStatusCode(created.status().code()), created.status().message(),
             response);
    return;
  }
  const uint64_t id = ids_.Next();
  auto hosted = std::make_unique<Hosted>(Hosted{id,
                                                caller_->client,
                                                Topic(id),
                                                std::move(created).value(),
                                                p2p::BitFrame(),
                                                encoding,
                                                rate,
                                                period,
                                                memory,
                                                now,
                                                now,
                                                world::Action::kSteady,
                                                {}});
  if (rate > 0) {
    // A real-time world runs from creation on: start its first episode now.
    hosted->world.Reset();
    hosted->world.Render(hosted->frame);
    FillObservation(id, hosted->world, hosted->frame, encoding, 0, hosted->observation);
  }
  ++stats_.worlds_created;
  world_memory_bytes_ += memory;
  ClientUsage& owner = usage_[caller_->client];
  ++owner.worlds;
  owner.memory_bytes += memory;
  spdlog::debug("world {} created (seed {}, {}), {} open", id, req.seed(),
                rate > 0 ? fmt::format("real time {} Hz", rate) : "lock-step", worlds_.size() + 1);

  auto* spec = response.mutable_create_world()->mutable_spec();
  spec->set_world_id(id);
  *spec->mutable_config() = ConfigToProto(*config);
  spec->set_width(static_cast<uint32_t>(config->width));
  spec->set_height(static_cast<uint32_t>(config->height));
  spec->set_encoding(encoding);
  for (auto a : {world::Action::kUp, world::Action::kDown, world::Action::kSteady}) {
    spec->add_actions(ActionToProto(a));
  }
  spec->set_reward_min(-1);
  spec->set_reward_max(1);
  spec->set_max_steps(static_cast<uint32_t>(config->max_steps));
  spec->set_tick_rate_hz(rate);
  spec->set_stream_topic(hosted->topic);
  worlds_.emplace(id, std::move(hosted));
}

template <typename Reply>
WorldService::Hosted* WorldService::Find(uint64_t world_id, Reply& response) {
  auto it = worlds_.find(world_id);
  if (it == worlds_.end()) {
    SetError(pong::v1::ERROR_CODE_NOT_FOUND,
             fmt::format("world {} is not open on this server (never created, closed, or "
                         "reaped after the idle timeout); {}",
                         world_id, kWorldHint),
             response);
    return nullptr;
  }
  if (it->second->owner != caller_->client) {
    ++stats_.permission_denied;
    SetError(pong::v1::ERROR_CODE_PERMISSION_DENIED,
             fmt::format("world {} belongs to another client: only the client that created it "
                         "may reset, step or close it or read its ground truth (anyone may "
                         "watch its frames on the stream, topic world/{}/); create a world of "
                         "your own with CreateWorld",
                         world_id, world_id),
             response);
    return nullptr;
  }
  return it->second.get();
}

WorldService::WorldMap::iterator WorldService::Remove(WorldMap::iterator it) {
  const Hosted& h = *it->second;
  world_memory_bytes_ -= h.memory_bytes;
  auto owner = usage_.find(h.owner);
  if (--owner->second.worlds == 0) {
    usage_.erase(owner);
  } else {
    owner->second.memory_bytes -= h.memory_bytes;
  }
  return worlds_.erase(it);
}

template <typename Reply>
void WorldService::OnReset(const pong::v1::Reset& req, Clock::time_point now, Reply& response) {
  Hosted* h = Find(req.world_id(), response);
  if (h == nullptr) return;
  h->last_touch = now;
  if (req.has_seed()) {
    h->world.Reset(req.seed());
  } else {
    h->world.Reset();
  }
  h->world.Render(h->frame);
  if (h->tick_rate_hz > 0) h->next_tick = now;
  FillObservation(h->id, h->world, h->frame, h->encoding, 0, h->observation);
  *response.mutable_observation() = h->observation;
  Publish(*h, h->observation, pong::v1::ACTION_UNSPECIFIED);
}

template <typename Reply>
void WorldService::OnStep(const pong::v1::Step& req, Clock::time_point now, Reply& response) {
  Hosted* h = Find(req.world_id(), response);
  if (h == nullptr) return;
  h->last_touch = now;
  auto action = ActionFromProto(req.action());
  if (!action.ok()) {
    SetError(pong::v1::ErrorCodeFromStatusCode(action.status().code()), action.status().message(),
             response);
    return;
  }
  if (h->tick_rate_hz > 0) {
    // Real time: the clock advances the world; the latest action wins.
    h->latest_action = *action;
    *response.mutable_observation() = h->observation;
    return;
  }
  if (!h->world.started()) {
    SetError(pong::v1::ERROR_CODE_FAILED_PRECONDITION,
             fmt::format("world {} has no episode in progress; send Reset first", h->id), response);
    return;
  }
  if (h->world.episode_over()) {
    const auto& s = h->world.state();
    SetError(pong::v1::ERROR_CODE_FAILED_PRECONDITION,
             fmt::format("episode {} of world {} is over ({} at step {}); send Reset to start "
                         "the next episode",
                         s.episode, h->id, s.terminated ? "terminated" : "truncated", s.step),
             response);
    return;
  }
  const world::StepOutcome out = h->world.Step(*action);
  ++stats_.steps;
  h->world.Render(h->frame);
  FillObservation(h->id, h->world, h->frame, h->encoding, out.reward,
                  *response.mutable_observation());
  Publish(*h, response.observation(), req.action());
}

uint64_t WorldService::BatchReplyBound(const pong::v1::Batch& req) const {
  uint64_t bound = 0;
  for (const auto& item : req.items()) {
    bound += kBatchItemOverheadBytes;
    const uint64_t id = item.has_reset() ? item.reset().world_id() : item.step().world_id();
    if (auto it = worlds_.find(id); it != worlds_.end()) {
      const auto& config = it->second->world.config();
      bound += MaxEncodedFrameBytes(static_cast<uint64_t>(config.width),
                                    static_cast<uint64_t>(config.height), it->second->encoding);
    }
  }
  return bound;
}

void WorldService::OnBatch(const pong::v1::Batch& req, Clock::time_point now,
                           pong::v1::Response& response) {
  const int items = req.items_size();
  if (static_cast<uint64_t>(items) > options_.max_batch_items) {
    SetError(pong::v1::ERROR_CODE_INVALID_ARGUMENT,
             fmt::format("batch of {} items is over this server's limit of {} "
                         "(HandshakeReply.max_batch_items, pong-server --max-batch-items); "
                         "nothing was run: split it into smaller batches",
                         items, options_.max_batch_items),
             response);
    return;
  }
  if (const uint64_t bound = BatchReplyBound(req); bound > options_.max_queued_bytes) {
    SetError(pong::v1::ERROR_CODE_TOO_LARGE,
             fmt::format("the reply to this batch of {} items could take {} bytes, over this "
                         "server's limit of {} bytes for one client's replies "
                         "(HandshakeReply.max_queued_bytes); nothing was run: send fewer items "
                         "per batch",
                         items, bound, options_.max_queued_bytes),
             response);
    return;
  }
  // The previous batch reply's results are overwritten in place (HandleBytes keeps them), so
  // their observations and frame buffers are reused.
  auto* results = response.mutable_batch()->mutable_results();
  while (results->size() > items) results->RemoveLast();
  while (results->size() < items) results->Add();
  for (int i = 0; i < items; ++i) {
    const auto& item = req.items(i);
    pong::v1::BatchResult& result = (*results)[i];
    switch (item.kind_case()) {
      case pong::v1::BatchItem::kReset:
        OnReset(item.reset(), now, result);
        break;
      case pong::v1::BatchItem::kStep:
        OnStep(item.step(), now, result);
        break;
      case pong::v1::BatchItem::KIND_NOT_SET:
        SetError(pong::v1::ERROR_CODE_UNKNOWN_REQUEST,
                 fmt::format("batch item {} has no kind this server knows (BatchItem.kind unset "
                             "or a newer field number); an item is a reset or a step",
                             i),
                 result);
        break;
    }
  }
}

Clock::time_point WorldService::Tick(Clock::time_point now) {
  auto next = Clock::time_point::max();
  for (auto& [id, h] : worlds_) {
    if (h->tick_rate_hz <= 0) continue;
    const Clock::duration period = h->period;
    // Catch up at most a few ticks after a stall, rather than bursting; then the schedule
    // restarts from now, so a world ticks at most kMaxCatchUpTicks times per call.
    int budget = kMaxCatchUpTicks;
    while (h->next_tick <= now && budget-- > 0) {
      if (h->world.episode_over()) h->world.Reset();
      const world::StepOutcome out = h->world.Step(h->latest_action);
      ++stats_.steps;
      h->world.Render(h->frame);
      FillObservation(id, h->world, h->frame, h->encoding, out.reward, h->observation);
      Publish(*h, h->observation, ActionToProto(h->latest_action));
      h->next_tick += period;
    }
    if (h->next_tick <= now) h->next_tick = now + period;
    next = std::min(next, h->next_tick);
  }
  return next;
}

void WorldService::Publish(const Hosted& h, const pong::v1::Observation& observation,
                           int wire_action) {
  if (sink_ == nullptr || !sink_->Wants(h.topic)) return;
  *stream_frame_.mutable_observation() = observation;
  stream_frame_.set_action(static_cast<pong::v1::Action>(wire_action));
  sink_->Publish(h.topic, stream_frame_);
}

void WorldService::OnClose(const pong::v1::CloseWorld& req, pong::v1::Response& response) {
  if (Find(req.world_id(), response) == nullptr) return;
  Remove(worlds_.find(req.world_id()));
  spdlog::debug("world {} closed, {} open", req.world_id(), worlds_.size());
  response.mutable_close_world()->set_world_id(req.world_id());
}

size_t WorldService::ReapIdle(Clock::time_point now) {
  if (options_.idle_timeout.count() == 0) return 0;
  size_t reaped = 0;
  for (auto it = worlds_.begin(); it != worlds_.end();) {
    if (now - it->second->last_touch > options_.idle_timeout) {
      spdlog::info("world {} reaped after {} s idle", it->first,
                   std::chrono::duration<double>(options_.idle_timeout).count());
      it = Remove(it);
      ++reaped;
    } else {
      ++it;
    }
  }
  stats_.worlds_reaped += reaped;
  return reaped;
}

void WorldService::OnList(const pong::v1::ListWorlds& req, Clock::time_point now,
                          pong::v1::Response& response) {
  if (req.all_clients() && !caller_->may_list_all) {
    SetError(pong::v1::ERROR_CODE_PERMISSION_DENIED,
             "ListWorlds.all_clients is for operators: on a CURVE server only the keys of "
             "pong-server --operator-keys may list every client's worlds; ask without "
             "all_clients to list your own",
             response);
    return;
  }
  auto* reply = response.mutable_list_worlds();
  for (const auto& [id, h] : worlds_) {
    const bool owned = h->owner == caller_->client;
    if (!owned && !req.all_clients()) continue;
    auto* w = reply->add_worlds();
    w->set_owned(owned);
    w->set_world_id(id);
    w->set_episode(static_cast<uint32_t>(h->world.state().episode));
    w->set_step(static_cast<uint32_t>(h->world.state().step));
    w->set_tick_rate_hz(h->tick_rate_hz);
    w->set_idle_seconds(std::chrono::duration<double>(now - h->last_touch).count());
  }
  reply->set_requests(stats_.requests);
  reply->set_errors(stats_.errors);
  reply->set_dropped(stats_.dropped);
  reply->set_steps(stats_.steps);
  reply->set_worlds_created(stats_.worlds_created);
  reply->set_worlds_reaped(stats_.worlds_reaped);
  reply->set_uptime_seconds(std::chrono::duration<double>(now - started_).count());
  reply->set_pipelining_rejected(stats_.pipelining_rejected);
  reply->set_world_memory_bytes(world_memory_bytes_);
  const auto usage = usage_.find(caller_->client);
  reply->set_client_world_memory_bytes(usage == usage_.end() ? 0 : usage->second.memory_bytes);
  reply->set_permission_denied(stats_.permission_denied);
}

void WorldService::OnGroundTruth(const pong::v1::GetGroundTruth& req,
                                 pong::v1::Response& response) {
  if (!options_.ground_truth) {
    SetError(pong::v1::ERROR_CODE_PERMISSION_DENIED,
             "ground truth is off on this server; start pong-server with --ground-truth "
             "(for tests and tools only)",
             response);
    return;
  }
  Hosted* h = Find(req.world_id(), response);
  if (h == nullptr) return;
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
  p2p::BitFrame background;
  h->world.RenderBackground(background);
  EncodeFrame(background, pong::v1::FRAME_ENCODING_PACKED_BITS, *gt->mutable_background());
}

}  // namespace pong::server
