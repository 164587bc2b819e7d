#include "server/server.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <google/protobuf/stubs/logging.h>

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <string_view>
#include <system_error>
#include <thread>
#include <unordered_map>
#include <vector>
#include <zmq.hpp>

#include "server/connection_tracker.h"
#include "server/local_endpoint.h"
#include "server/socket_monitor.h"
#include "server/zap_handler.h"

namespace pong::server {
namespace {

constexpr auto kMaxWait = std::chrono::milliseconds(100);
constexpr auto kStatsEvery = std::chrono::seconds(30);
// How often new stream subscriptions are read: a spectator's frames start within this.
constexpr auto kSubscriptionsEvery = std::chrono::milliseconds(10);
// How often queued replies are offered again to clients that do not read them.
constexpr auto kBacklogRetry = std::chrono::milliseconds(1);

// The most requests served between two rounds of ticks and housekeeping.
constexpr int kServeBatch = 256;

// What became of a reply offered to the request socket.
enum class SendResult { kSent, kPipeFull, kClientGone };
// Bytes of a stream message besides its frame's pixels (topic, observation fields).
constexpr uint64_t kStreamMessageOverhead = 1024;

// Hashes routing ids as string views, so a reply's identity frame is looked up without a copy.
struct IdentityHash {
  using is_transparent = void;
  size_t operator()(std::string_view id) const { return std::hash<std::string_view>{}(id); }
};

// libprotobuf's own log lines (e.g. a request with invalid UTF-8 in a string field) go to
// spdlog. The server answers such input itself, so protobuf's ERROR is a warning here: it is
// about a client's bytes, not a fault of the server.
void LogProtobuf(google::protobuf::LogLevel level, const char* filename, int line,
                 const std::string& message) {
  switch (level) {
    case google::protobuf::LOGLEVEL_INFO:
      spdlog::debug("protobuf {}:{}: {}", filename, line, message);
      return;
    case google::protobuf::LOGLEVEL_WARNING:
    case google::protobuf::LOGLEVEL_ERROR:
      spdlog::warn("protobuf {}:{}: {}", filename, line, message);
      return;
    case google::protobuf::LOGLEVEL_FATAL:
      spdlog::critical("protobuf {}:{}: {}", filename, line, message);
      return;
  }
}

// A request served by the shard threads (threads > 1): its envelope, its bytes and the request
// parsed from them at arrival to route it (the service counts and answers it when the job runs,
// so that a listing counts exactly the requests before it; the bytes answer a request that
// did not parse, and count in its client's queued bytes), its response, and how far it got.
// Its state is read and written by the transport's thread only; `parts` and the response are
// shared with the shard threads serving it.
struct Job {
  enum class State { kWaiting, kRunning, kDone };
  std::string identity;
  Caller caller;
  Clock::time_point now;
  std::string bytes;
  pong::v1::Request request;
  pong::v1::Response response;
  bool parsed = false;        // `request` holds `bytes` parsed
  bool batch = false;         // a Batch, run shard by shard
  uint64_t mask = 0;          // WorldService::ShardMask (0: on no world, or unparsed)
  std::atomic<int> parts{0};  // shards still serving it
  State state = State::kWaiting;
  std::string payload;  // the serialized response, once done
};

// A reply queued for one client: sent, or to be sent when its pipe takes it, in order. A
// job's reply is its payload once the job is done; until then nothing behind it leaves.
struct QueuedReply {
  bool req_style;  // a REQ client: an empty delimiter frame goes before the payload
  bool refusal;    // a RESOURCE_EXHAUSTED answer to a request over the pipelining limit
  std::string payload;
  std::unique_ptr<Job> job;
  bool ready() const { return job == nullptr || job->state == Job::State::kDone; }
  const std::string& bytes() const { return job == nullptr ? payload : job->payload; }
};

// The replies queued for one client, oldest first. Replies and refusals are bounded apart:
// replies by max_pipelined_requests and max_queued_bytes (beyond them requests are refused),
// refusals by max_queued_bytes of their own (beyond it requests are dropped unanswered,
// counted in ListWorlds' dropped), so a client that sends forever without reading cannot grow
// the server's memory without bound. Requests still being served count as replies.
struct Backlog {
  std::deque<QueuedReply> replies;
  size_t answers = 0;  // replies that are not refusals
  uint64_t bytes = 0;  // of those replies, and of the requests waiting to be served
  uint64_t refusal_bytes = 0;
  size_t waiting = 0;  // jobs not yet dispatched
  size_t running = 0;  // jobs on the shard threads
};

// Jobs finished by the shard threads, for the transport's thread, which an eventfd wakes.
class Completions {
 public:
  Completions() : fd_(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
    if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
  }
  ~Completions() { close(fd_); }
  Completions(const Completions&) = delete;
  Completions& operator=(const Completions&) = delete;

  void Push(Job* job) {
    {
      const std::lock_guard lock(mutex_);
      jobs_.push_back(job);
    }
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = write(fd_, &one, sizeof(one));
  }
  // The finished jobs, oldest first; clears the wake-up.
  void Take(std::vector<Job*>& out) {
    uint64_t count;
    [[maybe_unused]] const ssize_t n = read(fd_, &count, sizeof(count));
    const std::lock_guard lock(mutex_);
    out.swap(jobs_);
    jobs_.clear();
  }
  int fd() const { return fd_; }

 private:
  int fd_;
  std::mutex mutex_;
  std::vector<Job*> jobs_;
};

// Answers a job's whole request: one parsed on arrival is counted and served as it is, without
// parsing its bytes again; one that did not parse is answered from its bytes (with the error).
void Answer(WorldService& service, Job& job) {
  if (job.parsed) {
    service.CountRequest(job.response);
    service.Handle(job.request, job.now, job.caller, job.response);
  } else {
    service.HandleBytes(job.bytes.data(), job.bytes.size(), job.now, job.caller, job.response);
  }
}

// Serves its part of a job on `shard`; true when it was the last part, so the job is done (and
// its response serialized).
bool RunPart(WorldService& service, Job& job, int shard) {
  if (job.batch) {
    service.RunBatchShard(job.request, shard, job.now, job.caller, job.response);
  } else {
    Answer(service, job);
  }
  if (job.parts.fetch_sub(1, std::memory_order_acq_rel) != 1) return false;
  job.response.SerializeToString(&job.payload);
  return true;
}

// One shard's thread (shards 1..N-1): serves the parts of jobs on its shard in the order they
// were posted, ticks the shard's real-time worlds and reaps its idle ones.
class ShardThread {
 public:
  ShardThread(int shard, WorldService& service, Completions& completions)
      : shard_(shard), service_(service), completions_(completions), thread_([this] { Run(); }) {}
  ~ShardThread() {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }
  ShardThread(const ShardThread&) = delete;
  ShardThread& operator=(const ShardThread&) = delete;

  // Queues `job`'s part on this shard; a null job only wakes the thread (to tick a world that
  // just became due).
  void Post(Job* job) {
    {
      const std::lock_guard lock(mutex_);
      queue_.push_back(job);
    }
    wake_.notify_one();
  }
  uint64_t parts_served() const { return served_.load(std::memory_order_relaxed); }

 private:
  void Run() {
    auto next_tick = Clock::time_point::max();
    auto next_reap = Clock::now() + std::chrono::seconds(1);
    std::vector<Job*> batch;
    while (true) {
      {
        std::unique_lock lock(mutex_);
        const auto deadline = std::min({next_tick, next_reap, Clock::now() + kMaxWait});
        wake_.wait_until(lock, deadline, [&] { return stop_ || !queue_.empty(); });
        if (stop_) return;
        batch.swap(queue_);
      }
      for (Job* job : batch) {
        if (job == nullptr) continue;
        served_.fetch_add(1, std::memory_order_relaxed);
        if (RunPart(service_, *job, shard_)) completions_.Push(job);
      }
      batch.clear();
      const auto now = Clock::now();
      next_tick = service_.TickShard(shard_, now);
      if (now >= next_reap) {
        service_.ReapIdleShard(shard_, now);
        next_reap = now + std::chrono::seconds(1);
      }
    }
  }

  const int shard_;
  WorldService& service_;
  Completions& completions_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<Job*> queue_;
  bool stop_ = false;
  std::atomic<uint64_t> served_{0};
  std::thread thread_;  // last: starts once the rest is built
};

// Publishes on an XPUB socket and tracks which topics have subscribers, so frames are only
// built for worlds someone watches. XPUB passes a topic's first subscribe and last unsubscribe.
// Shard threads publish too, so the socket and the topics are behind a lock (ZeroMQ allows a
// socket to move between threads with a full memory barrier, which the lock is).
class XpubSink final : public StreamSink {
 public:
  explicit XpubSink(zmq::socket_t* socket) : socket_(socket) {}

  bool Wants(std::string_view topic) override {
    if (socket_ == nullptr || !any_.load(std::memory_order_relaxed)) return false;
    const std::lock_guard lock(mutex_);
    return std::any_of(topics_.begin(), topics_.end(),
                       [&](const std::string& t) { return topic.starts_with(t); });
  }

  void Publish(std::string_view topic, const pong::v1::StreamFrame& frame) override {
    const std::lock_guard lock(mutex_);
    frame.SerializeToString(&buffer_);
    // Non-blocking: a slow spectator loses frames (PUB semantics), the server never waits.
    socket_->send(zmq::buffer(topic), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    socket_->send(zmq::buffer(buffer_), zmq::send_flags::dontwait);
  }

  // Reads the subscription messages waiting on the XPUB socket.
  void ReadSubscriptions() {
    const std::lock_guard lock(mutex_);
    zmq::message_t msg;
    while (socket_->recv(msg, zmq::recv_flags::dontwait)) OnSubscription(msg);
    any_.store(!topics_.empty(), std::memory_order_relaxed);
  }

 private:
  // Handles one subscription message from the XPUB socket.
  void OnSubscription(const zmq::message_t& msg) {
    if (msg.size() == 0) return;
    const auto* data = static_cast<const char*>(msg.data());
    std::string topic(data + 1, msg.size() - 1);
    if (data[0] == 1) {
      spdlog::debug("stream subscriber for '{}'", topic);
      topics_.insert(std::move(topic));
    } else if (data[0] == 0) {
      topics_.erase(topic);
    }
  }

  zmq::socket_t* socket_;
  std::mutex mutex_;
  std::atomic<bool> any_{false};  // some topic has a subscriber
  std::set<std::string> topics_;
  std::string buffer_;
};

std::string LastEndpoint(zmq::socket_t& s) { return s.get(zmq::sockopt::last_endpoint); }

// Refuses a plain bind that the network could reach.
p2p::Status CheckLocal(const std::string& endpoint, const char* flag) {
  if (IsLocalEndpoint(endpoint)) return p2p::Status::Ok();
  return p2p::FailedPrecondition(fmt::format(
      "refusing to serve plain (unauthenticated, unencrypted) connections on {} '{}': without "
      "CURVE only loopback (127.0.0.0/8, ::1, localhost), ipc:// and inproc:// endpoints are "
      "allowed. Enable CURVE with --curve-secret-key SERVER.key --authorized-keys CLIENTS "
      "(keys from pong-keygen; see docs/SECURITY.md), bind a loopback address, or pass "
      "--insecure to accept anyone who can reach that address",
      flag, endpoint));
}

// Makes `socket` a CURVE server with `secret_key`, authenticated through ZAP.
void MakeCurveServer(zmq::socket_t& socket, const std::string& secret_key) {
  socket.set(zmq::sockopt::curve_server, true);
  socket.set(zmq::sockopt::curve_secretkey, secret_key);
  socket.set(zmq::sockopt::zap_domain, "pong");
}

// The service's options as the server runs them: its shards and what the handshake tells
// clients of the transport.
ServiceOptions EffectiveServiceOptions(const ServerOptions& options) {
  ServiceOptions service = options.service;
  service.shards = std::clamp<uint32_t>(options.threads, 1, kMaxShards);
  service.heartbeat_interval = options.heartbeat_interval;
  service.disconnect_grace = options.disconnect_grace;
  return service;
}

}  // namespace

struct Server::Impl {
  Impl(zmq::context_t& ctx, const ServerOptions& opts)
      : options(opts),
        context(ctx),
        router(ctx, zmq::socket_type::router),
        xpub(ctx, zmq::socket_type::xpub),
        sink(opts.stream.empty() ? nullptr : &xpub),
        service(EffectiveServiceOptions(opts), &sink),
        tracker(opts.disconnect_grace) {}
  ~Impl() {
    // The shard threads go first: they may still be serving jobs that backlogs own.
    shard_threads.clear();
  }

  // Receives and answers one request; `flags` none = wait up to the socket's receive timeout.
  // False when no request came.
  bool ServeRequest(zmq::recv_flags flags);
  // Receives a request's first part with `flags`, spinning first when busy-polling a
  // blocking receive.
  bool ReceiveFirst(zmq::message_t& part, zmq::recv_flags flags);
  // Serves requests for up to `wait` (ticks and housekeeping wait meanwhile): the first one
  // within `wait`, then more while they come in that time, up to kServeBatch of them.
  void ServeFor(std::chrono::milliseconds wait);
  // Whether the request just served lets ServeFor go on: it dispatched no job to a shard
  // thread (whose completion only the poll of RunSharded sees) and created no world (a
  // real-time one is scheduled by the next tick).
  bool ServeMore() const;
  // Sends `response` to the client of `envelope`, or queues it behind that client's earlier
  // replies when its pipe is full. `refusal`: the response refuses a pipelined request.
  void Reply(std::vector<zmq::message_t>& envelope, bool refusal = false);
  // Who sent the request whose envelope starts with `identity` and whose payload is `payload`.
  const Caller& CallerOf(const zmq::message_t& identity, zmq::message_t& payload);
  // Sends one reply without blocking.
  SendResult TrySend(std::string_view identity, bool req_style, zmq::message_t& payload);
  // Offers queued replies again, in order; drops (and counts) those of clients that are gone.
  void FlushBacklogs();
  // Sends what `backlog` of `identity` has ready, in order, up to its first unfinished job.
  void Flush(const std::string& identity, Backlog& backlog);

  // The shard threads' path (threads > 1): queues the request of `parts` as a job of its
  // client and serves it, now or once the client's earlier requests allow.
  void ServeJob(const Caller& caller, Clock::time_point now);
  // Whether a request may be served here at once, as with one thread: it is on shard 0 or on
  // no world, no Batch, and its client has nothing queued or running. Wakes the thread of a
  // real-time world it creates.
  bool ServesHere(const zmq::message_t& identity, const zmq::message_t& payload);
  void WakeForRealTime(const pong::v1::Request& request, const pong::v1::Response& reply);
  pong::v1::Request routed;  // reused: the request ServesHere parsed
  // Starts serving `job`: its parts on shard 0 and on no shard here, the others on their
  // threads. True when it finished here.
  bool Dispatch(Job& job);
  // Dispatches the waiting jobs of `backlog` that may run now, in order.
  void DispatchWaiting(Backlog& backlog);
  // Takes the jobs the shard threads finished, and sends what they complete.
  void TakeCompletions();
  // A job of `backlog` finished.
  static void Finished(Backlog& backlog, Job& job);
  std::unique_ptr<Job> NewJob();
  void Recycle(std::unique_ptr<Job> job);

  // Reads the socket monitors: closed connections into the tracker, failed handshakes into
  // the statistics.
  void ReadMonitor(Clock::time_point now);
  // Notes the connection a request came over; `fd` is its descriptor (< 0: none, inproc).
  void NoteConnection(std::string_view identity, int fd, const Caller& caller);
  // Closes the worlds of clients whose connections closed more than the grace period ago.
  void ReapDisconnected(Clock::time_point now);
  void LogStats(uint64_t& last_requests);

  // The loops of Run: one thread, or the transport's thread beside the shard threads.
  void RunSingle(const std::atomic<bool>& stop);
  void RunSharded(const std::atomic<bool>& stop);
  // What both loops do between requests: subscriptions, reaping, disconnects, statistics.
  void Housekeeping(Clock::time_point now, bool reap_all);

  ServerOptions options;
  zmq::context_t& context;
  std::unique_ptr<ZapHandler> zap;  // CURVE only; before the sockets, so it outlives them
  zmq::socket_t router;
  zmq::socket_t xpub;
  std::unique_ptr<SocketMonitor> monitor;         // the router's, set by Create
  std::unique_ptr<SocketMonitor> stream_monitor;  // the stream socket's; null: no stream
  std::vector<int> closed_fds;  // reused: the connections the monitor reported closed
  bool tracking = false;        // disconnect_grace > 0: closed connections reach the tracker
  XpubSink sink;
  WorldService service;
  ConnectionTracker tracker;
  std::string endpoint;
  std::string stream_endpoint;
  pong::v1::Response response;
  std::string out;
  std::vector<zmq::message_t> parts;
  // Keyed by the client's routing identity; only clients with replies queued (or requests
  // being served) have an entry.
  std::unordered_map<std::string, Backlog, IdentityHash, std::equal_to<>> backlogs;
  Caller caller;  // reused: the caller of the request being served
  // The connection the tracker last noted (routing id and descriptor; -1: none since the
  // monitor last reported a closed connection): a request over it has nothing to tell.
  std::string noted_identity;
  int noted_fd = -1;

  // threads > 1 only.
  Completions completions;
  std::vector<std::unique_ptr<ShardThread>> shard_threads;  // shard i + 1
  std::vector<Job*> finished;
  std::vector<std::unique_ptr<Job>> spare_jobs;
  size_t spare_bytes = 0;    // reply buffer capacity the spare jobs hold
  uint64_t served_here = 0;  // jobs and job parts this thread served
  size_t outstanding = 0;    // jobs whose completion the shard threads will report
  bool served_job = false;   // the request just served went the shard threads' path

  Clock::time_point next_subscriptions;
  Clock::time_point next_monitor;
  Clock::time_point next_reap;
  Clock::time_point next_stats;
  uint64_t last_requests = 0;
};

namespace {

// Jobs kept for reuse, with their reply buffers (so that a client stepping large frames costs
// no fresh allocation per request), and the most reply bytes the kept jobs may hold together.
constexpr size_t kSpareJobs = 64;
constexpr size_t kSpareJobBytes = 16 << 20;
// How often the socket monitors are read for closed connections and failed handshakes.
constexpr auto kMonitorEvery = std::chrono::milliseconds(10);

}  // namespace

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Server::~Server() = default;

p2p::Result<std::unique_ptr<Server>> Server::Create(zmq::context_t& context,
                                                    const ServerOptions& options) {
  google::protobuf::SetLogHandler(&LogProtobuf);
  const bool curve = !options.curve_secret_key.empty();
  if (!curve && !options.insecure) {
    if (auto s = CheckLocal(options.bind, "--bind"); !s.ok()) return s;
    if (!options.stream.empty()) {
      if (auto s = CheckLocal(options.stream, "--stream"); !s.ok()) return s;
    }
  }
  auto impl = std::make_unique<Impl>(context, options);
  if (curve) {
    if (options.authorized_keys.empty()) {
      return p2p::InvalidArgument(
          "CURVE needs the clients' public keys (--authorized-keys FILE|DIR): with none, no "
          "client could connect");
    }
    auto zap = ZapHandler::Start(context, options.authorized_keys);
    if (!zap.ok()) return zap.status();
    impl->zap = std::move(zap).value();
    try {
      MakeCurveServer(impl->router, options.curve_secret_key);
      if (!options.stream.empty()) MakeCurveServer(impl->xpub, options.curve_secret_key);
    } catch (const zmq::error_t& e) {
      return p2p::InvalidArgument(fmt::format(
          "cannot use the CURVE secret key: {} (a Z85 key of 40 characters, the PREFIX.key "
          "pong-keygen writes)",
          e.what()));
    }
  }
  try {
    impl->router.set(zmq::sockopt::linger, 0);
    // A hard cap far above the reply-able limit protects memory; below it, oversized
    // requests get a TOO_LARGE reply.
    impl->router.set(zmq::sockopt::maxmsgsize,
                     static_cast<int64_t>(options.service.max_message_bytes) * 4 + 4096);
    // Mandatory routing: a send to a client whose pipe is full fails (EAGAIN) instead of
    // dropping the reply, so the reply can be queued; a client that is gone is EHOSTUNREACH.
    impl->router.set(zmq::sockopt::router_mandatory, true);
    // A client that reconnects with its routing id (the C++ client keeps a random one across
    // its sockets) takes over the id from its previous, dead connection, so it keeps its worlds.
    impl->router.set(zmq::sockopt::router_handover, true);
    if (options.heartbeat_interval.count() > 0) {
      impl->router.set(zmq::sockopt::heartbeat_ivl,
                       static_cast<int>(options.heartbeat_interval.count()));
      impl->router.set(zmq::sockopt::heartbeat_timeout,
                       static_cast<int>(options.heartbeat_timeout.count()));
      impl->router.set(zmq::sockopt::heartbeat_ttl,
                       static_cast<int>(options.heartbeat_timeout.count()));
    }
    impl->tracking = options.disconnect_grace.count() > 0;
    impl->monitor = std::make_unique<SocketMonitor>(context, impl->router, impl->tracking, curve);
    Bind(impl->router, options.bind);
    impl->endpoint = LastEndpoint(impl->router);
  } catch (const zmq::error_t& e) {
    return p2p::Unavailable(
        fmt::format("cannot bind the request socket to '{}': {}; pick "
                    "another --bind endpoint",
                    options.bind, e.what()));
  }
  if (!options.stream.empty()) {
    try {
      impl->xpub.set(zmq::sockopt::linger, 0);
      // ZeroMQ bounds a subscriber's queue in messages; bound it in bytes by allowing as many
      // messages as the largest possible frame fits into max_queued_bytes (at most 1,000).
      const uint64_t largest =
          options.service.max_frame_pixels + kStreamMessageOverhead;  // FRAME_ENCODING_BYTES
      const uint64_t messages =
          std::clamp<uint64_t>(options.service.max_queued_bytes / largest, 1, 1000);
      impl->xpub.set(zmq::sockopt::sndhwm, static_cast<int>(messages));
      impl->stream_monitor = std::make_unique<SocketMonitor>(context, impl->xpub, false, curve);
      Bind(impl->xpub, options.stream);
      impl->stream_endpoint = LastEndpoint(impl->xpub);
    } catch (const zmq::error_t& e) {
      return p2p::Unavailable(
          fmt::format("cannot bind the stream socket to '{}': {}; pick "
                      "another --stream endpoint",
                      options.stream, e.what()));
    }
  }
  for (int shard = 1; shard < impl->service.shards(); ++shard) {
    impl->shard_threads.push_back(
        std::make_unique<ShardThread>(shard, impl->service, impl->completions));
  }
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

const std::string& Server::endpoint() const { return impl_->endpoint; }
const std::string& Server::stream_endpoint() const { return impl_->stream_endpoint; }
const WorldService& Server::service() const { return impl_->service; }

SendResult Server::Impl::TrySend(std::string_view identity, bool req_style,
                                 zmq::message_t& payload) {
  try {
    if (!router.send(zmq::buffer(identity), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      return SendResult::kPipeFull;
    }
  } catch (const zmq::error_t& e) {
    if (e.num() != EHOSTUNREACH) throw;
    return SendResult::kClientGone;
  }
  // Once the identity frame is accepted the rest of the message is too.
  if (req_style) router.send(zmq::message_t(), zmq::send_flags::sndmore);
  router.send(payload, zmq::send_flags::dontwait);
  return SendResult::kSent;
}

void Server::Impl::Reply(std::vector<zmq::message_t>& envelope, bool refusal) {
  const std::string_view identity(envelope[0].data<char>(), envelope[0].size());
  const bool req_style = envelope.size() == 2;
  auto queued = backlogs.find(identity);
  if (queued == backlogs.end()) {
    // Serialized straight into the message ZeroMQ sends, which takes it without a copy.
    zmq::message_t payload(response.ByteSizeLong());
    response.SerializeWithCachedSizesToArray(payload.data<uint8_t>());
    const SendResult sent = TrySend(identity, req_style, payload);
    if (sent == SendResult::kSent) return;
    if (sent == SendResult::kClientGone) {
      service.CountDropped();  // the client left before its reply
      return;
    }
    out.assign(payload.data<char>(), payload.size());
    queued = backlogs.emplace(std::string(identity), Backlog{}).first;
  } else {
    response.SerializeToString(&out);
  }
  Backlog& backlog = queued->second;
  if (refusal) {
    backlog.refusal_bytes += out.size();
  } else {
    ++backlog.answers;
    backlog.bytes += out.size();
  }
  backlog.replies.push_back(QueuedReply{req_style, refusal, out, nullptr});
}

void Server::Impl::Flush(const std::string& identity, Backlog& backlog) {
  while (!backlog.replies.empty() && backlog.replies.front().ready()) {
    QueuedReply& front = backlog.replies.front();
    zmq::message_t payload(front.bytes().data(), front.bytes().size());
    const SendResult sent = TrySend(identity, front.req_style, payload);
    if (sent == SendResult::kPipeFull) return;
    if (sent == SendResult::kClientGone) {
      spdlog::debug("dropping a reply for a client that is gone");
      service.CountDropped();
    }
    if (front.refusal) {
      backlog.refusal_bytes -= front.bytes().size();
    } else {
      --backlog.answers;
      backlog.bytes -= front.bytes().size();
    }
    if (front.job != nullptr) Recycle(std::move(front.job));
    backlog.replies.pop_front();
  }
}

void Server::Impl::FlushBacklogs() {
  for (auto it = backlogs.begin(); it != backlogs.end();) {
    Flush(it->first, it->second);
    it = it->second.replies.empty() ? backlogs.erase(it) : std::next(it);
  }
}

const Caller& Server::Impl::CallerOf(const zmq::message_t& identity, zmq::message_t& payload) {
  caller.client.clear();
  if (options.curve_secret_key.empty()) {
    caller.client.append("connection:").append(identity.data<char>(), identity.size());
    caller.may_list_all = true;
    caller.authenticated = false;
    return caller;
  }
  // The ZAP handler admitted this connection with its public key as the User-Id.
  const char* key = payload.gets("User-Id");
  caller.client.append("curve:").append(key);
  caller.may_list_all = options.operator_keys.contains(key);
  caller.authenticated = true;
  return caller;
}

void Server::Impl::ReadMonitor(Clock::time_point now) {
  closed_fds.clear();
  uint64_t failed = monitor->Read(closed_fds);
  if (stream_monitor != nullptr) failed += stream_monitor->Read(closed_fds);  // adds none
  if (failed > 0) service.CountFailedHandshakes(failed);
  for (const int fd : closed_fds) {
    tracker.OnDisconnected(fd, now);
    noted_fd = -1;
  }
}

void Server::Impl::NoteConnection(std::string_view identity, int fd, const Caller& from) {
  if (!tracking || fd < 0) return;
  // The tracker knows this connection from its previous request, and nothing closed since.
  if (fd == noted_fd && identity == noted_identity) return;
  // A new descriptor for this routing id may be one the kernel reused after another
  // connection closed: that close's event is already queued, and is read first.
  if (tracker.Rebinds(identity, fd)) ReadMonitor(Clock::now());
  tracker.OnMessage(identity, fd, from.client);
  noted_identity.assign(identity);
  noted_fd = fd;
}

namespace {

// `client` (a Caller::client) for the log: a routing id may hold any bytes, shown as hex
// escapes.
std::string Printable(const std::string& client) {
  std::string out;
  for (const char c : client) {
    if (c >= 0x20 && c < 0x7f) {
      out += c;
    } else {
      out += fmt::format("\\x{:02x}", static_cast<unsigned char>(c));
    }
  }
  return out;
}

}  // namespace

void Server::Impl::ReapDisconnected(Clock::time_point now) {
  ReadMonitor(now);
  for (const std::string& client : tracker.TakeExpired(now)) {
    const size_t closed = service.CloseWorldsOf(client);
    if (closed > 0) {
      spdlog::info("closed {} worlds of {}: its connections closed {} s ago", closed,
                   Printable(client),
                   std::chrono::duration<double>(options.disconnect_grace).count());
    }
  }
}

std::unique_ptr<Job> Server::Impl::NewJob() {
  if (spare_jobs.empty()) return std::make_unique<Job>();
  std::unique_ptr<Job> job = std::move(spare_jobs.back());
  spare_jobs.pop_back();
  spare_bytes -= job->payload.capacity();
  return job;
}

void Server::Impl::Recycle(std::unique_ptr<Job> job) {
  const size_t held = job->payload.capacity();
  if (spare_jobs.size() >= kSpareJobs || spare_bytes + held > kSpareJobBytes) return;
  spare_bytes += held;
  spare_jobs.push_back(std::move(job));
}

bool Server::Impl::ServesHere(const zmq::message_t& identity, const zmq::message_t& payload) {
  if (!backlogs.empty() &&
      backlogs.contains(std::string_view(identity.data<char>(), identity.size()))) {
    return false;
  }
  if (payload.size() > service.options().max_message_bytes ||
      !routed.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
    return false;
  }
  return routed.kind_case() != pong::v1::Request::kBatch && service.ShardMask(routed) <= 1;
}

void Server::Impl::WakeForRealTime(const pong::v1::Request& request,
                                   const pong::v1::Response& reply) {
  if (request.kind_case() != pong::v1::Request::kCreateWorld ||
      request.create_world().tick_rate_hz() <= 0 || !reply.has_create_world()) {
    return;
  }
  // A real-time world's shard thread ticks it from now on: wake it to schedule the ticks.
  const int shard = service.ShardOf(reply.create_world().spec().world_id());
  if (shard > 0) shard_threads[static_cast<size_t>(shard - 1)]->Post(nullptr);
}

bool Server::Impl::Dispatch(Job& job) {
  job.state = Job::State::kRunning;
  if (job.batch) {
    // Counted and checked whole here; a batch refused whole, or an empty one, is answered now.
    service.CountRequest(job.response);
    if (!service.BeginBatch(job.request, job.caller, job.response) || job.mask == 0) {
      job.response.SerializeToString(&job.payload);
      return true;
    }
  } else if (job.mask <= 1) {
    // On shard 0 or on no shard: served here, now.
    ++served_here;
    Answer(service, job);
    job.response.SerializeToString(&job.payload);
    if (job.mask == 0) WakeForRealTime(job.request, job.response);
    return true;
  }
  job.parts.store(std::popcount(job.mask), std::memory_order_relaxed);
  for (uint64_t rest = job.mask & ~uint64_t{1}; rest != 0; rest &= rest - 1) {
    shard_threads[static_cast<size_t>(std::countr_zero(rest) - 1)]->Post(&job);
  }
  if ((job.mask & 1) != 0) {
    ++served_here;
    return RunPart(service, job, 0);
  }
  return false;
}

void Server::Impl::Finished(Backlog& backlog, Job& job) {
  if (job.state == Job::State::kRunning) --backlog.running;
  job.state = Job::State::kDone;
  backlog.bytes += job.payload.size();
}

void Server::Impl::DispatchWaiting(Backlog& backlog) {
  for (QueuedReply& slot : backlog.replies) {
    if (backlog.waiting == 0) return;
    if (slot.job == nullptr || slot.job->state != Job::State::kWaiting) continue;
    Job& job = *slot.job;
    // A request on no world waits for the earlier requests to be done.
    if (job.mask == 0 && backlog.running > 0) return;
    --backlog.waiting;
    backlog.bytes -= job.bytes.size();
    if (Dispatch(job)) {
      job.state = Job::State::kDone;
      backlog.bytes += job.payload.size();
    } else {
      ++backlog.running;
      ++outstanding;
    }
  }
}

void Server::Impl::ServeJob(const Caller& from, Clock::time_point now) {
  std::string identity = parts[0].to_string();
  const bool req_style = parts.size() == 3;
  std::unique_ptr<Job> job = NewJob();
  job->identity = identity;
  job->caller = from;
  job->now = now;
  job->state = Job::State::kWaiting;
  const zmq::message_t& payload = parts.back();
  job->bytes.assign(payload.data<char>(), payload.size());
  // A request that does not parse is on no world: the service answers it when it runs.
  job->parsed = payload.size() <= service.options().max_message_bytes &&
                job->request.ParseFromArray(payload.data(), static_cast<int>(payload.size()));
  job->batch = job->parsed && job->request.kind_case() == pong::v1::Request::kBatch;
  job->mask = job->parsed ? service.ShardMask(job->request) : 0;
  Backlog& backlog = backlogs[identity];
  ++backlog.answers;
  if (backlog.waiting > 0 || (job->mask == 0 && backlog.running > 0)) {
    ++backlog.waiting;
    backlog.bytes += job->bytes.size();
  } else if (Dispatch(*job)) {
    job->state = Job::State::kDone;
    backlog.bytes += job->payload.size();
  } else {
    ++backlog.running;
    ++outstanding;
  }
  backlog.replies.push_back(QueuedReply{req_style, false, {}, std::move(job)});
  Flush(identity, backlog);
  if (backlog.replies.empty()) backlogs.erase(identity);
}

void Server::Impl::TakeCompletions() {
  completions.Take(finished);
  for (Job* job : finished) {
    --outstanding;
    auto it = backlogs.find(job->identity);
    Backlog& backlog = it->second;
    Finished(backlog, *job);
    DispatchWaiting(backlog);
    Flush(it->first, backlog);
    if (backlog.replies.empty()) backlogs.erase(it);
  }
  finished.clear();
}

bool Server::Impl::ServeRequest(zmq::recv_flags flags) {
  served_job = false;
  parts.clear();
  // One whole multipart message: [identity, (empty delimiter)?, payload].
  while (true) {
    zmq::message_t part;
    // ZeroMQ delivers the parts of a message together, so only the first can be missing.
    if (parts.empty() ? !ReceiveFirst(part, flags)
                      : !router.recv(part, zmq::recv_flags::dontwait)) {
      return false;
    }
    const bool more = part.more();
    parts.push_back(std::move(part));
    if (!more) break;
  }
  const auto now = Clock::now();
  if (parts.size() < 2) {  // no identity: cannot happen on ROUTER, but never trust it
    service.CountDropped();
    return true;
  }
  zmq::message_t& payload = parts.back();
  // Envelope = everything before the payload (identity, and a REQ client's empty delimiter).
  const bool req_style = parts.size() == 3 && parts[1].size() == 0;
  if (parts.size() > 2 && !req_style) {
    // Several payload frames: answer the sender, the request is ambiguous.
    service.Reject(pong::v1::ERROR_CODE_MALFORMED,
                   fmt::format("request arrived as {} frames; send one serialized "
                               "pong.v1.Request per message",
                               parts.size() - 1),
                   response);
    std::vector<zmq::message_t> envelope;
    envelope.push_back(std::move(parts[0]));
    Reply(envelope);
    return true;
  }
  const Caller& from = CallerOf(parts[0], payload);
  NoteConnection(std::string_view(parts[0].data<char>(), parts[0].size()),
                 zmq_msg_get(payload.handle(), ZMQ_SRCFD), from);
  if (auto queued = backlogs.empty()
                        ? backlogs.end()
                        : backlogs.find(std::string_view(parts[0].data<char>(), parts[0].size()));
      queued != backlogs.end()) {
    const Backlog& backlog = queued->second;
    const auto& limits = service.options();
    if (backlog.refusal_bytes >= limits.max_queued_bytes) {
      service.CountDropped();
      return true;
    }
    if (backlog.answers >= limits.max_pipelined_requests ||
        backlog.bytes >= limits.max_queued_bytes) {
      service.RefusePipelined(payload.data(), payload.size(), backlog.answers, backlog.bytes,
                              response);
      parts.pop_back();
      Reply(parts, /*refusal=*/true);
      return true;
    }
  }
  if (!shard_threads.empty() && !ServesHere(parts[0], payload)) {
    ServeJob(from, now);
    served_job = true;
    return true;
  }
  if (shard_threads.empty()) {
    service.HandleBytes(payload.data(), payload.size(), now, from, response);
  } else {
    // ServesHere parsed it into `routed`.
    service.CountRequest(response);
    service.Handle(routed, now, from, response);
    WakeForRealTime(routed, response);
  }
  parts.pop_back();
  Reply(parts);
  return true;
}

void Server::Impl::ServeFor(std::chrono::milliseconds wait) {
  // Blocking receives only, each with the time left as its timeout. A receive that finds no
  // request costs ZeroMQ two system calls (its fork check and a poll of its mailbox), and a
  // blocking one makes the same check before it waits, so a lock-step client's request costs
  // one receive here, as in a bare ROUTER loop. Housekeeping that falls due cuts the time
  // short, so that it runs on time while requests keep coming.
  const auto until = [&] {
    auto t = Clock::now() + wait;
    if (!stream_endpoint.empty()) t = std::min(t, next_subscriptions);
    t = std::min(t, next_monitor);
    return t;
  }();
  router.set(zmq::sockopt::rcvtimeo, static_cast<int>(wait.count()));
  if (!ServeRequest(zmq::recv_flags::none)) return;
  for (int served = 1; served < kServeBatch && ServeMore(); ++served) {
    // Queued replies are offered again by the caller's loop.
    if (!backlogs.empty()) return;
    const auto left = until - Clock::now();
    if (left <= Clock::duration::zero()) return;
    router.set(zmq::sockopt::rcvtimeo,
               static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(left).count()));
    if (!ServeRequest(zmq::recv_flags::none)) return;
  }
}

bool Server::Impl::ReceiveFirst(zmq::message_t& part, zmq::recv_flags flags) {
  if (flags == zmq::recv_flags::none && options.busy_poll.count() > 0) {
    const auto until = Clock::now() + options.busy_poll;
    do {
      if (router.recv(part, zmq::recv_flags::dontwait)) return true;
    } while (Clock::now() < until);
  }
  return router.recv(part, flags).has_value();
}

bool Server::Impl::ServeMore() const {
  return !served_job && outstanding == 0 && !response.has_create_world();
}

void Server::Impl::LogStats(uint64_t& last) {
  const ServiceStats st = service.stats();
  if (st.requests == last) return;
  last = st.requests;
  std::string per_thread;
  if (service.shards() > 1) {
    for (int shard = 0; shard < service.shards(); ++shard) {
      const uint64_t served =
          shard == 0 ? served_here : shard_threads[static_cast<size_t>(shard - 1)]->parts_served();
      per_thread += fmt::format("{}thread {}: {} served, {} steps", shard == 0 ? "; " : ", ", shard,
                                served, service.shard_stats(shard).steps);
    }
  }
  spdlog::info(
      "{} worlds open; {} requests, {} steps, {} errors, {} dropped, {} worlds closed after a "
      "disconnect, {} handshakes failed so far{}",
      service.open_worlds(), st.requests, st.steps, st.errors, st.dropped, st.worlds_disconnected,
      st.handshakes_failed, per_thread);
}

void Server::Impl::Housekeeping(Clock::time_point now, bool reap_all) {
  if (!stream_endpoint.empty() && now >= next_subscriptions) {
    sink.ReadSubscriptions();
    next_subscriptions = now + kSubscriptionsEvery;
  }
  if (now >= next_monitor) {
    ReapDisconnected(now);
    next_monitor = now + kMonitorEvery;
  }
  if (now >= next_reap) {
    if (reap_all) {
      service.ReapIdle(now);
    } else {
      service.ReapIdleShard(0, now);
    }
    next_reap = now + std::chrono::seconds(1);
  }
  if (now >= next_stats) {
    LogStats(last_requests);
    next_stats = now + kStatsEvery;
  }
}

void Server::Impl::RunSingle(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) {
    try {
      auto now = Clock::now();
      FlushBacklogs();
      const auto next_tick = service.Tick(now);
      auto wait = kMaxWait;
      if (next_tick != Clock::time_point::max()) {
        wait = std::clamp(std::chrono::duration_cast<std::chrono::milliseconds>(next_tick - now),
                          std::chrono::milliseconds(0), kMaxWait);
      }
      if (!backlogs.empty()) wait = std::min<std::chrono::milliseconds>(wait, kBacklogRetry);
      ServeFor(wait);
      Housekeeping(Clock::now(), /*reap_all=*/true);
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;  // a signal: the stop flag decides
      spdlog::error("transport error, continuing: {}", e.what());
    } catch (const std::exception& e) {
      spdlog::error("unexpected error, continuing: {}", e.what());
    }
  }
}

void Server::Impl::RunSharded(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) {
    try {
      auto now = Clock::now();
      FlushBacklogs();
      const auto next_tick = service.TickShard(0, now);
      auto wait = kMaxWait;
      if (next_tick != Clock::time_point::max()) {
        wait = std::clamp(std::chrono::duration_cast<std::chrono::milliseconds>(next_tick - now),
                          std::chrono::milliseconds(0), kMaxWait);
      }
      // Replies waiting for a full pipe are retried soon; replies waiting for a shard thread
      // are sent when it wakes this thread.
      const bool pipe_full = std::any_of(backlogs.begin(), backlogs.end(), [](const auto& b) {
        return !b.second.replies.empty() && b.second.replies.front().ready();
      });
      if (pipe_full) wait = std::min<std::chrono::milliseconds>(wait, kBacklogRetry);
      if (outstanding == 0) {
        // No shard thread will report anything: wait in blocking receives, as with one
        // thread, so that a lock-step request costs the same.
        ServeFor(wait);
      } else {
        zmq::pollitem_t items[] = {{router.handle(), 0, ZMQ_POLLIN, 0},
                                   {nullptr, completions.fd(), ZMQ_POLLIN, 0}};
        zmq::poll(items, 2, wait);
        if ((items[1].revents & ZMQ_POLLIN) != 0) TakeCompletions();
        if ((items[0].revents & ZMQ_POLLIN) != 0) {
          for (int i = 0; i < kServeBatch && ServeRequest(zmq::recv_flags::dontwait); ++i) {
          }
        }
      }
      Housekeeping(Clock::now(), /*reap_all=*/false);
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;  // a signal: the stop flag decides
      spdlog::error("transport error, continuing: {}", e.what());
    } catch (const std::exception& e) {
      spdlog::error("unexpected error, continuing: {}", e.what());
    }
  }
}

void Server::Run(const std::atomic<bool>& stop) {
  Impl& s = *impl_;
  spdlog::info(
      "{} serving requests on {}{} with {} thread{}", s.options.service.server_name, s.endpoint,
      s.stream_endpoint.empty() ? "" : fmt::format(", streaming frames on {}", s.stream_endpoint),
      s.service.shards(), s.service.shards() == 1 ? "" : "s");
  const auto now = Clock::now();
  s.next_subscriptions = now;
  s.next_monitor = now;
  s.next_reap = now + std::chrono::seconds(1);
  s.next_stats = now + kStatsEvery;
  if (s.shard_threads.empty()) {
    s.RunSingle(stop);
  } else {
    s.RunSharded(stop);
  }
  const ServiceStats st = s.service.stats();
  spdlog::info("shutting down: {} worlds open, {} requests served, {} steps",
               s.service.open_worlds(), st.requests, st.steps);
}

}  // namespace pong::server
