#pragma once

// WorldService: the server's logic with no transport. It owns the hosted worlds, answers
// parsed Requests with Responses (decode -> call world -> encode), ticks real-time worlds,
// reaps idle ones and counts what it did. The transport (server.h) owns the sockets.
//
// Thread-safe. The worlds are split into ServiceOptions::shards shards (world `id` lives in
// shard `id % shards`), each behind its own lock; what is global (world ids, the world limit,
// the memory budget, each client's quotas) is the WorldRegistry's, behind its own lock. So any
// thread may call any method; requests on worlds of different shards run in parallel, requests on
// one shard one at a time. A world's results depend only on the order of its own requests, never on
// which thread runs them. The multi-threaded server (server.h) gives each shard one thread:
// it answers a request on one shard, or on none, with Handle, and splits a Batch over several
// shards with BeginBatch and RunBatchShard.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "common/mutex.h"
#include "pong/v1/pong.pb.h"
#include "server/request_metrics.h"
#include "server/service_error.h"
#include "server/world_registry.h"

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
  // Bytes of replies held unread for one client (queued by the server and in ZeroMQ's send
  // queue of its connection), and of stream data queued for one subscriber.
  uint64_t max_queued_bytes = 64ull << 20;
  // Bytes of replies held unread for all clients together; beyond it every client's requests
  // get RESOURCE_EXHAUSTED and are not executed. The refusals have as many of their own.
  uint64_t max_total_queued_bytes = 256ull << 20;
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
  // Shards the worlds are split into, 1..kMaxShards; a new world goes to the shard where its
  // client has the fewest worlds (then the one with the fewest worlds), so one client's
  // worlds spread evenly and a client's first world lands in shard 0.
  uint32_t shards = 1;
  // Instead, each client's worlds in one shard: its first world in the shard with the fewest
  // worlds, the next ones beside it. For an embedded server, whose clients are threads each
  // stepping its own worlds on its own thread: no two of them wait for one shard's lock.
  bool place_by_client = false;
  // The transport's heartbeat interval and the time after which it closes the worlds of a
  // client whose connections are all gone (0 = off), told to clients in the handshake.
  std::chrono::milliseconds heartbeat_interval{0};
  std::chrono::milliseconds disconnect_grace{0};
  // Accepted real-time tick rates, steps per second: the period 1 / rate lies in
  // [1 / max_tick_rate_hz, 1 / min_tick_rate_hz], a duration the clock represents exactly enough.
  double min_tick_rate_hz = 1e-3;
  double max_tick_rate_hz = 1000;
  // Count requests by type and error code, their handling time and the serving threads' CPU
  // time (WorldService::request_metrics(), for pong-server --metrics). Off: none of it is
  // measured, and the request path pays one branch.
  bool metrics = false;
};

// The most shards a WorldService may have (a request's shards are a 64-bit mask).
inline constexpr uint32_t kMaxShards = 64;

// Where streamed frames go. The transport implements it with a PUB socket. Called from the
// thread of the shard whose world published, so with several shards it must be thread-safe.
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

// Running totals, reported by ListWorlds (and per shard by WorldService::shard_stats).
struct ServiceStats {
  uint64_t requests = 0;
  uint64_t errors = 0;
  uint64_t dropped = 0;
  uint64_t steps = 0;
  uint64_t worlds_created = 0;
  uint64_t worlds_reaped = 0;
  uint64_t pipelining_rejected = 0;
  uint64_t permission_denied = 0;    // requests that named another client's world
  uint64_t worlds_disconnected = 0;  // of worlds_reaped: closed by CloseWorldsOf
  uint64_t handshakes_failed = 0;    // connections refused or lost in their ZMTP handshake
  uint64_t worlds_closed = 0;        // by CloseWorld
  uint64_t frames_published = 0;     // stream frames handed to the sink (someone watched)
};

// The memory a hosted world holds, as counted against ServiceOptions::max_world_memory_bytes:
// its rendered and background frames (one bit per pixel), its latest observation and one
// reply or stream frame in flight (each in the world's encoding), for ROW_RUNS its
// RowRunEncoder's (one more packed frame, its encoding and 4 bytes a row; for ROW_DELTA also 4
// bytes per 64 bytes of a packed frame), and a fixed 4 KiB for the rest.
uint64_t WorldMemoryBytes(uint64_t width, uint64_t height, pong::v1::FrameEncoding encoding);

// Bytes one item of a BatchReply may take at most, besides its frame's data: the result and
// observation headers and fields (under 100 bytes), or an item's error message.
inline constexpr uint64_t kBatchItemOverheadBytes = 512;
// Bytes a reply may take besides its frame's data: its request id and an observation's fields
// (under 100 bytes), an error's code and message, a handshake reply's fields.
inline constexpr uint64_t kReplyOverheadBytes = 4096;
// Bytes one world's entry of a ListWorldsReply takes at most (six fields, under 50).
inline constexpr uint64_t kListEntryBytes = 64;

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
  // Counts a request and parses `data` into `request`; false when it is too large or does not
  // parse, with the error in `response`. HandleBytes is ParseRequest, then Handle.
  bool ParseRequest(const void* data, size_t size, pong::v1::Request& request,
                    pong::v1::Response& response);
  // Counts a request that the caller parsed itself, as ParseRequest counts one, and clears
  // `response` for its answer.
  void CountRequest(pong::v1::Response& response);
  // Answers `request` from `caller`, handed over as a message by a caller in this process
  // (embedded/embedded_server.h), as HandleBytes answers it serialized in `size` bytes: counted,
  // TOO_LARGE over max_message_bytes, else Handle. No serialization, no parse.
  void HandleMessage(const pong::v1::Request& request, size_t size, Clock::time_point now,
                     const Caller& caller, pong::v1::Response& response);
  // Answers one parsed request from `caller`. Never throws.
  void Handle(const pong::v1::Request& request, Clock::time_point now, const Caller& caller,
              pong::v1::Response& response);

  // Which shards `request` names worlds of, a bit per shard: a Reset, Step, CloseWorld or
  // GetGroundTruth its world's shard, a Batch its items' shards; 0 for a request on no world
  // (Handshake, CreateWorld, ListWorlds, an unknown kind), which touches no shard's worlds.
  uint64_t ShardMask(const pong::v1::Request& request) const;
  int ShardOf(uint64_t world_id) const { return static_cast<int>(world_id % shards_.size()); }
  int shards() const { return static_cast<int>(shards_.size()); }
  // The most bytes the reply to `request` (of `request_bytes` serialized) can take, given the
  // worlds open now: a Reset's or Step's its world's largest frame in the world's encoding
  // (MaxEncodedFrameBytes), a GetGroundTruth's its world's packed background, a Batch's
  // kBatchItemOverheadBytes and the largest frame of each item's world (at most
  // max_queued_bytes: a batch over it is refused whole), a ListWorlds' kListEntryBytes per
  // open world, each plus kReplyOverheadBytes; any other's
  // kReplyOverheadBytes plus `request_bytes` (a created world's spec repeats its config). A
  // world a request names that is not open adds nothing: the reply is an error. It reads no
  // world's state, so it never waits for a shard that is serving. Any thread.
  uint64_t ReplyBound(const pong::v1::Request& request, size_t request_bytes) const;
  // A Batch run shard by shard: BeginBatch counts it, checks it whole (its size, its reply's
  // bound) and sizes `response` to one result per item; false when it answered the batch with
  // an error instead (nothing to run). Then RunBatchShard(shard) runs the items on that
  // shard's worlds into their results, once per shard of ShardMask, on any threads, in any
  // order or at once. `response` must be the same object throughout.
  bool BeginBatch(const pong::v1::Request& request, const Caller& caller,
                  pong::v1::Response& response);
  void RunBatchShard(const pong::v1::Request& request, int shard, Clock::time_point now,
                     const Caller& caller, pong::v1::Response& response);
  // Counts a batch whose last shard (`shard`) ran, `now` being its arrival (request metrics
  // only): Handle does so itself, a server running the shards apart once all are done.
  void FinishBatch(const pong::v1::Request& request, int shard, Clock::time_point now,
                   const pong::v1::Response& response);

  // Advances every real-time world whose tick is due; returns the time of the next tick
  // (Clock::time_point::max() when there are no real-time worlds). TickShard: one shard's.
  Clock::time_point Tick(Clock::time_point now);
  Clock::time_point TickShard(int shard, Clock::time_point now);
  // Closes worlds idle for longer than the idle timeout; returns how many. ReapIdleShard: in
  // one shard.
  size_t ReapIdle(Clock::time_point now);
  size_t ReapIdleShard(int shard, Clock::time_point now);
  // Closes every world `client` (a Caller::client) owns, counted as reaped: the transport
  // calls it when the client's connections are gone. Returns how many.
  size_t CloseWorldsOf(const std::string& client);
  // Answers a message the transport could not hand over as one request (e.g. several
  // payload frames) with an error, counting it.
  void Reject(pong::v1::ErrorCode code, const std::string& message, pong::v1::Response& response);
  // Answers a request the transport will not execute because its sender holds too many replies
  // unread (`queued_replies`, `queued_bytes`), or all clients do (`total_bytes`):
  // RESOURCE_EXHAUSTED, echoing the request's id when it parses. Counted in ListWorlds'
  // pipelining_rejected.
  void RefusePipelined(const void* data, size_t size, size_t queued_replies, uint64_t queued_bytes,
                       uint64_t total_bytes, pong::v1::Response& response);
  // The same for a request handed over as a message of `size` bytes serialized (HandleMessage).
  void RefusePipelined(const pong::v1::Request& request, size_t size, size_t queued_replies,
                       uint64_t queued_bytes, uint64_t total_bytes, pong::v1::Response& response);
  // Answers a request whose routing id is bound to another CURVE key (server/connection_watch.h)
  // with PERMISSION_DENIED, counted in ListWorlds' permission_denied; nothing is executed.
  void RefuseRoutingId(pong::v1::Response& response);
  // Counts messages that got no reply (e.g. a bad envelope, or replies to a vanished client).
  void CountDropped(uint64_t n = 1);
  // Counts connections whose handshake failed (the transport's socket monitor sees them): on
  // a CURVE server refused keys, wrong server keys and plain clients. ListWorlds reports them.
  void CountFailedHandshakes(uint64_t n);

  // Records the calling thread as the one serving `shard` (its CPU time is a metric); nothing
  // without ServiceOptions::metrics.
  void NoteThread(int shard);
  // The request metrics (ServiceOptions::metrics), or null. Read by any thread.
  const RequestMetrics* request_metrics() const { return metrics_.get(); }

  const ServiceOptions& options() const { return options_; }
  // The totals over every shard and the requests on none.
  ServiceStats stats() const;
  // What the requests on shard `shard`'s worlds did (its steps, errors, reaped worlds).
  ServiceStats shard_stats(int shard) const;
  size_t open_worlds() const;

 private:
  // RefusePipelined's answer; `request` null when it did not parse or was over the size limit.
  void RefuseQueued(const pong::v1::Request* request, size_t queued_replies, uint64_t queued_bytes,
                    uint64_t total_bytes, pong::v1::Response& response);
  // True when a request of `size` bytes is within max_message_bytes; else TOO_LARGE into
  // `response`.
  bool FitsMessageLimit(size_t size, pong::v1::Response& response);
  // Counts in the metrics a request answered with an error before it was parsed.
  void CountUnparsed(Clock::time_point now, const pong::v1::Response& response);
  struct Hosted;
  using WorldMap = std::map<uint64_t, std::unique_ptr<Hosted>>;
  // A world's frame as its replies carry it.
  struct FrameShape {
    uint32_t width;
    uint32_t height;
    pong::v1::FrameEncoding encoding;
  };
  // The most bytes a frame of world `world_id` takes in the world's encoding, or in
  // PACKED_BITS when `packed` (a ground truth's background); 0 when the world is not open.
  uint64_t FrameBound(uint64_t world_id, bool packed) const;
  // One shard's or the requests-on-no-shard share of ServiceStats. Each counter is written by
  // whichever thread holds the lock of what it counts and read by any (ListWorlds, the log).
  struct Counters {
    std::atomic<uint64_t> requests{0};
    std::atomic<uint64_t> errors{0};
    std::atomic<uint64_t> dropped{0};
    std::atomic<uint64_t> steps{0};
    std::atomic<uint64_t> worlds_created{0};
    std::atomic<uint64_t> worlds_reaped{0};
    std::atomic<uint64_t> pipelining_rejected{0};
    std::atomic<uint64_t> permission_denied{0};
    std::atomic<uint64_t> worlds_disconnected{0};
    std::atomic<uint64_t> handshakes_failed{0};
    std::atomic<uint64_t> worlds_closed{0};
    std::atomic<uint64_t> frames_published{0};

    void AddTo(ServiceStats& s) const {
      s.requests += requests.load(std::memory_order_relaxed);
      s.errors += errors.load(std::memory_order_relaxed);
      s.dropped += dropped.load(std::memory_order_relaxed);
      s.steps += steps.load(std::memory_order_relaxed);
      s.worlds_created += worlds_created.load(std::memory_order_relaxed);
      s.worlds_reaped += worlds_reaped.load(std::memory_order_relaxed);
      s.pipelining_rejected += pipelining_rejected.load(std::memory_order_relaxed);
      s.permission_denied += permission_denied.load(std::memory_order_relaxed);
      s.worlds_disconnected += worlds_disconnected.load(std::memory_order_relaxed);
      s.handshakes_failed += handshakes_failed.load(std::memory_order_relaxed);
      s.worlds_closed += worlds_closed.load(std::memory_order_relaxed);
      s.frames_published += frames_published.load(std::memory_order_relaxed);
    }
  };

  // A shard's worlds, behind its lock; aligned so that two shards' counters never share a cache
  // line.
  struct alignas(64) Shard {
    p2p::Mutex mutex;
    // Ordered by id so listings and ticks are deterministic.
    WorldMap worlds GUARDED_BY(mutex);
    // Each open world's frame, behind a lock of its own (taken after `mutex`, held for a
    // lookup) so that ReplyBound reads it while the shard's thread serves.
    mutable p2p::Mutex frames_mutex;
    std::unordered_map<uint64_t, FrameShape> frames GUARDED_BY(frames_mutex);
    Counters counters;
  };
  // Who a request is from and where what it does is counted.
  struct Call {
    const Caller& caller;
    Counters& counters;
  };
  // A world CreateWorld asked for, once validated: what it will be, before it is admitted.
  struct NewWorld;
  // `Reply` is where an answer goes: a Response (a single request) or a BatchResult (one item
  // of a Batch); both have an `error` and an `observation` case, so a Reset or Step runs the
  // same code alone or in a batch. Fail is the one place a failure becomes a wire error
  // (counted in the call's errors).
  template <typename Reply>
  static void Fail(Call& call, const ServiceError& failure, Reply& reply);
  // Fail for a request refused before it has a caller (too large, malformed, refused while
  // queued), counted in the server's errors alone.
  void FailUnattributed(const ServiceError& failure, pong::v1::Response& response);
  // The world `world_id` of `shard` when it is open and belongs to the caller; otherwise
  // NOT_FOUND or PERMISSION_DENIED. Every request that names a world, and every item of a
  // batch, looks it up here.
  ServiceResult<Hosted*> Find(Shard& shard, Call& call, uint64_t world_id) REQUIRES(shard.mutex);
  // Closes the world at `it` of `shard`, releasing its memory from the server's and its
  // owner's totals.
  WorldMap::iterator Remove(Shard& shard, WorldMap::iterator it) REQUIRES(shard.mutex);
  // Answers one parsed request (Handle without its metrics).
  void Serve(const pong::v1::Request& request, Clock::time_point now, const Caller& caller,
             pong::v1::Response& response);
  // Handles a request on one shard's world (Reset, Step, CloseWorld, GetGroundTruth).
  void HandleOnShard(const pong::v1::Request& request, Clock::time_point now, const Caller& caller,
                     pong::v1::Response& response);
  // Prepares `response` for a new answer; keeps a previous batch reply's results for OnBatch
  // to overwrite, so that a client sending batches costs no allocation per item.
  static void Prepare(pong::v1::Response& response);
  // The handlers: each answers into its reply, or returns why it could not.
  ServiceStatus OnHandshake(Call& call, const pong::v1::Handshake& req,
                            pong::v1::Response& response);
  // CreateWorld: validated (ValidateCreate: encoding, tick rate, config, frame size), admitted
  // by the registry (limits, quotas, its id and shard), then filled in (FillCreate: the world
  // joins its shard, the reply gets its spec).
  ServiceStatus OnCreate(Call& call, const pong::v1::CreateWorld& req, Clock::time_point now,
                         pong::v1::Response& response);
  ServiceResult<NewWorld> ValidateCreate(const pong::v1::CreateWorld& req) const;
  void FillCreate(Call& call, NewWorld& world, const Placement& placement, uint64_t seed,
                  Clock::time_point now, pong::v1::CreateWorldReply& reply);
  template <typename Reply>
  ServiceStatus OnReset(Shard& shard, Call& call, const pong::v1::Reset& req, Clock::time_point now,
                        Reply& response) REQUIRES(shard.mutex);
  template <typename Reply>
  ServiceStatus OnStep(Shard& shard, Call& call, const pong::v1::Step& req, Clock::time_point now,
                       Reply& response) REQUIRES(shard.mutex);
  // The most bytes the reply to `req` can take (kBatchItemOverheadBytes plus the largest
  // frame of each item's world).
  uint64_t BatchReplyBound(const pong::v1::Batch& req) const;
  ServiceStatus OnClose(Shard& shard, Call& call, const pong::v1::CloseWorld& req,
                        pong::v1::Response& response) REQUIRES(shard.mutex);
  ServiceStatus OnList(Call& call, const pong::v1::ListWorlds& req, Clock::time_point now,
                       pong::v1::Response& response);
  ServiceStatus OnGroundTruth(Shard& shard, Call& call, const pong::v1::GetGroundTruth& req,
                              pong::v1::Response& response) REQUIRES(shard.mutex);
  // Streams a frame of `hosted` when someone watches, counted in `counters`.
  void Publish(Counters& counters, const Hosted& hosted, const pong::v1::Observation& observation,
               int wire_action);
  // Closes the worlds of `shard` for which `condemned` holds, counted as reaped.
  template <typename Condemned>
  size_t Reap(Shard& shard, Condemned condemned) REQUIRES(shard.mutex);

  ServiceOptions options_;
  StreamSink* sink_;
  Clock::time_point started_;
  std::vector<std::unique_ptr<Shard>> shards_;
  // What requests on no shard did (handshakes, creations, listings, refused messages).
  std::unique_ptr<Counters> global_counters_;

  // Ids, limits, quotas and placement, global across the shards.
  WorldRegistry registry_;
  // ServiceOptions::metrics: one slot per shard (its thread's).
  std::unique_ptr<RequestMetrics> metrics_;
};

}  // namespace pong::server
