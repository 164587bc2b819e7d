#pragma once

// WorldService: the server's logic with no transport. It owns the hosted worlds, answers one
// parsed Request at a time with a Response (decode -> call world -> encode), ticks real-time
// worlds, reaps idle ones and counts what it did. The transport (server.h) owns the sockets.
// Not thread-safe: one thread drives it.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "pong/v1/pong.pb.h"
#include "server/world_ids.h"

namespace pong::server {

using Clock = std::chrono::steady_clock;

struct ServiceOptions {
  std::string server_name = "pong-server";
  // Requests larger than this many bytes get ERROR_CODE_TOO_LARGE. Range 1 KiB..64 MiB.
  uint32_t max_message_bytes = 1 << 20;
  // Worlds untouched by any request for this long are closed. 0 = never.
  std::chrono::milliseconds idle_timeout{std::chrono::minutes(10)};
  // Open worlds at most; CreateWorld beyond it gets RESOURCE_EXHAUSTED.
  uint32_t max_worlds = 4096;
  // Replies queued for one client that does not read them; a request beyond this many, or
  // beyond max_queued_bytes of queued replies, gets RESOURCE_EXHAUSTED and is not executed.
  uint32_t max_pipelined_requests = 1024;
  // Bytes of replies queued for one client, and of stream data queued for one subscriber.
  uint64_t max_queued_bytes = 64ull << 20;
  // Largest frame (width x height pixels) CreateWorld accepts: 1024 x 1024, a 1 MiB reply in
  // FRAME_ENCODING_BYTES.
  uint64_t max_frame_pixels = 1ull << 20;
  // Memory all open worlds may hold together (WorldMemoryBytes per world).
  uint64_t max_world_memory_bytes = 1ull << 30;
  // Items one Batch may carry; a longer batch gets INVALID_ARGUMENT whole. Range 1..65,536.
  // A batch is also refused whole (TOO_LARGE) when its reply could exceed max_queued_bytes
  // (BatchReplyBound).
  uint32_t max_batch_items = 1024;
  // Worlds one client (Caller::client) may have open at once, and the memory they may hold
  // together; CreateWorld beyond either gets RESOURCE_EXHAUSTED. A quarter of the server's
  // totals by default, so no one client can take every slot.
  uint32_t max_client_worlds = 1024;
  uint64_t max_client_world_memory_bytes = 256ull << 20;
  // Serve GetGroundTruth (tests and tools only). Off by default.
  bool ground_truth = false;
  // Accepted real-time tick rates, steps per second: the period 1 / rate lies in
  // [1 / max_tick_rate_hz, 1 / min_tick_rate_hz], a duration the clock represents exactly enough.
  double min_tick_rate_hz = 1e-3;
  double max_tick_rate_hz = 1000;
};

// Where streamed frames go. The transport implements it with a PUB socket.
class StreamSink {
 public:
  virtual ~StreamSink() = default;
  // Whether anyone listens to stream topic `topic` ("world/<id>/"); the service builds no
  // StreamFrame otherwise.
  virtual bool Wants(std::string_view topic) = 0;
  virtual void Publish(std::string_view topic, const pong::v1::StreamFrame& frame) = 0;
};

// Who sent a request, as the transport established it.
struct Caller {
  // Owns the worlds this caller creates; only the same client may Reset, Step, Close them or
  // read their ground truth. "curve:<Z85 public key>" for a CURVE-authenticated client (the
  // same across its connections), "connection:<routing id>" otherwise.
  std::string client;
  // ListWorlds{all_clients} is allowed (an operator).
  bool may_list_all = false;
  // The connection is CURVE-authenticated (HandshakeReply.authenticated).
  bool authenticated = false;
};

// Running totals, reported by ListWorlds.
struct ServiceStats {
  uint64_t requests = 0;
  uint64_t errors = 0;
  uint64_t dropped = 0;
  uint64_t steps = 0;
  uint64_t worlds_created = 0;
  uint64_t worlds_reaped = 0;
  uint64_t pipelining_rejected = 0;
  uint64_t permission_denied = 0;  // requests that named another client's world
};

// The memory a hosted world holds, as counted against ServiceOptions::max_world_memory_bytes:
// its rendered and background frames (one bit per pixel), its latest observation and one
// reply or stream frame in flight (each in the world's encoding), and a fixed 4 KiB for the
// rest.
uint64_t WorldMemoryBytes(uint64_t width, uint64_t height, pong::v1::FrameEncoding encoding);

// Bytes one item of a BatchReply may take at most, besides its frame's data: the result and
// observation headers and fields (under 100 bytes), or an item's error message.
inline constexpr uint64_t kBatchItemOverheadBytes = 512;

class WorldService {
 public:
  // `sink` (borrowed, may be null) receives streamed frames; it must outlive the service.
  WorldService(ServiceOptions options, StreamSink* sink);
  ~WorldService();
  WorldService(const WorldService&) = delete;
  WorldService& operator=(const WorldService&) = delete;

  // Parses `bytes` as a Request from `caller` and answers into `response` (cleared first).
  // Never throws: malformed, oversized or unknown requests become Error responses.
  void HandleBytes(const void* data, size_t size, Clock::time_point now, const Caller& caller,
                   pong::v1::Response& response);
  // Answers one parsed request from `caller`.
  void Handle(const pong::v1::Request& request, Clock::time_point now, const Caller& caller,
              pong::v1::Response& response);

  // Advances every real-time world whose tick is due; returns the time of the next tick
  // (Clock::time_point::max() when there are no real-time worlds).
  Clock::time_point Tick(Clock::time_point now);
  // Closes worlds idle for longer than the idle timeout; returns how many.
  size_t ReapIdle(Clock::time_point now);
  // Answers a message the transport could not hand over as one request (e.g. several
  // payload frames) with an error, counting it.
  void Reject(pong::v1::ErrorCode code, const std::string& message, pong::v1::Response& response);
  // Answers a request the transport will not execute because its sender has too many replies
  // queued: RESOURCE_EXHAUSTED, echoing the request's id when it parses. Counted in
  // ListWorlds' pipelining_rejected.
  void RefusePipelined(const void* data, size_t size, size_t queued_replies, uint64_t queued_bytes,
                       pong::v1::Response& response);
  // Counts messages that got no reply (e.g. a bad envelope, or replies to a vanished client).
  void CountDropped(uint64_t n = 1) { stats_.dropped += n; }

  const ServiceOptions& options() const { return options_; }
  const ServiceStats& stats() const { return stats_; }
  size_t open_worlds() const;

 private:
  struct Hosted;
  // What one client's open worlds hold, against max_client_worlds and its memory quota.
  struct ClientUsage {
    uint32_t worlds = 0;
    uint64_t memory_bytes = 0;
  };
  using WorldMap = std::map<uint64_t, std::unique_ptr<Hosted>>;
  // `Reply` is where an answer goes: a Response (a single request) or a BatchResult (one item
  // of a Batch); both have an `error` and an `observation` case, so a Reset or Step runs the
  // same code alone or in a batch.
  template <typename Reply>
  void SetError(pong::v1::ErrorCode code, const std::string& message, Reply& reply);
  // The world `world_id` when it is open and belongs to the current caller; otherwise null,
  // with NOT_FOUND or PERMISSION_DENIED in `reply`. Every request that names a world, and
  // every item of a batch, looks it up here.
  template <typename Reply>
  Hosted* Find(uint64_t world_id, Reply& reply);
  // Closes the world at `it`, releasing its memory from the server's and its owner's totals.
  WorldMap::iterator Remove(WorldMap::iterator it);
  void OnHandshake(const pong::v1::Handshake& req, pong::v1::Response& response);
  void OnCreate(const pong::v1::CreateWorld& req, Clock::time_point now,
                pong::v1::Response& response);
  template <typename Reply>
  void OnReset(const pong::v1::Reset& req, Clock::time_point now, Reply& reply);
  template <typename Reply>
  void OnStep(const pong::v1::Step& req, Clock::time_point now, Reply& reply);
  void OnBatch(const pong::v1::Batch& req, Clock::time_point now, pong::v1::Response& response);
  // The most bytes the reply to `req` can take (kBatchItemOverheadBytes plus the largest
  // frame of each item's world).
  uint64_t BatchReplyBound(const pong::v1::Batch& req) const;
  void OnClose(const pong::v1::CloseWorld& req, pong::v1::Response& response);
  void OnList(const pong::v1::ListWorlds& req, Clock::time_point now, pong::v1::Response& response);
  void OnGroundTruth(const pong::v1::GetGroundTruth& req, pong::v1::Response& response);
  void Publish(const Hosted& hosted, const pong::v1::Observation& observation, int wire_action);

  ServiceOptions options_;
  StreamSink* sink_;
  ServiceStats stats_;
  Clock::time_point started_;
  WorldIds ids_;
  uint64_t world_memory_bytes_ = 0;  // WorldMemoryBytes summed over the open worlds
  // Ordered by id so listings and ticks are deterministic.
  WorldMap worlds_;
  // Keyed by Caller::client; only clients with open worlds have an entry.
  std::map<std::string, ClientUsage> usage_;
  // The caller of the request being handled (set by Handle for its duration).
  const Caller* caller_ = nullptr;
  pong::v1::Request request_;  // reused parse buffer
  pong::v1::StreamFrame stream_frame_;
};

}  // namespace pong::server
