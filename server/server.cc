#include "server/server.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <google/protobuf/stubs/logging.h>

#include <algorithm>
#include <cerrno>
#include <string_view>
#include <vector>
#include <zmq.hpp>

#include "server/connection_watch.h"
#include "server/job.h"
#include "server/local_endpoint.h"
#include "server/reply_queues.h"
#include "server/shard_dispatch.h"
#include "server/stats_log.h"
#include "server/tick_timer.h"
#include "server/xpub_sink.h"
#include "server/zap_handler.h"

namespace pong::server {
namespace {

constexpr auto kMaxWait = std::chrono::milliseconds(100);
// How often new stream subscriptions are read: a spectator's frames start within this.
constexpr auto kSubscriptionsEvery = std::chrono::milliseconds(10);
// How often queued replies are offered again to clients that do not read them.
constexpr auto kBacklogRetry = std::chrono::milliseconds(1);
// How often the socket monitors are read for closed connections and failed handshakes.
constexpr auto kMonitorEvery = std::chrono::milliseconds(10);

// The most requests served between two rounds of ticks and housekeeping.
constexpr int kServeBatch = 256;

// Bytes of a stream message besides its frame's pixels (topic, observation fields).
constexpr uint64_t kStreamMessageOverhead = 1024;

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

// The transport: the sockets, and the loops of Run that receive requests and hand them to the
// parts that serve them (the service, the shard dispatch), answer through the reply queues and
// keep house (subscriptions, reaping, disconnects, statistics).
struct Server::Impl {
  Impl(zmq::context_t& ctx, const ServerOptions& opts)
      : options(opts),
        router(ctx, zmq::socket_type::router),
        xpub(ctx, zmq::socket_type::xpub),
        sink(opts.stream.empty() ? nullptr : &xpub),
        service(EffectiveServiceOptions(opts), &sink),
        queues(router, service, jobs),
        dispatch(service, queues, jobs),
        watch(opts.disconnect_grace, !opts.curve_secret_key.empty(), service, queues),
        stats(service, dispatch, Clock::now()) {}

  // Receives and answers one request; `flags` none = wait up to the socket's receive timeout.
  // False when no request came.
  bool ServeRequest(zmq::recv_flags flags);
  // Receives a request's first part with `flags`, spinning first when busy-polling a
  // blocking receive.
  bool ReceiveFirst(zmq::message_t& part, zmq::recv_flags flags);
  // Serves requests until `until` (ticks and housekeeping wait meanwhile): the first one
  // before `until`, then more while they come in that time, up to kServeBatch of them.
  // `tick`: `until` is a real-time tick's, kept to the microsecond.
  void ServeFor(Clock::time_point until, bool tick);
  // Serves the next request that comes before `until`; false when none came. A tick's time
  // is waited for with the TickTimer, any other to the millisecond with a blocking receive.
  bool ServeBefore(Clock::time_point until, bool tick);
  // When the loop serves until at `now`: the next tick `next_tick` or kMaxWait, sooner when
  // replies wait (`retry`) for a full pipe; `tick` says whether it is the tick's time.
  static Clock::time_point Deadline(Clock::time_point now, Clock::time_point next_tick, bool retry,
                                    bool& tick);
  // Whether the request just served lets ServeFor go on: it dispatched no job to a shard
  // thread (whose completion only the poll of RunSharded sees) and created no world (a
  // real-time one is scheduled by the next tick).
  bool ServeMore() const;
  // Who sent the request whose envelope starts with `identity` and whose payload is `payload`.
  const Caller& CallerOf(const zmq::message_t& identity, zmq::message_t& payload);

  // The loops of Run: one thread, or the transport's thread beside the shard threads.
  void RunSingle(const std::atomic<bool>& stop);
  void RunSharded(const std::atomic<bool>& stop);
  // What both loops do between requests: subscriptions, reaping, disconnects, statistics.
  void Housekeeping(Clock::time_point now, bool reap_all);

  ServerOptions options;
  std::unique_ptr<ZapHandler> zap;  // CURVE only; before the sockets, so it outlives them
  zmq::socket_t router;
  zmq::socket_t xpub;
  XpubSink sink;
  WorldService service;
  JobPool jobs;
  ReplyQueues queues;
  ShardDispatch dispatch;  // after the queues: its threads stop before the jobs they serve go
  ConnectionWatch watch;
  StatsLog stats;
  TickTimer timer;
  std::string endpoint;
  std::string stream_endpoint;
  pong::v1::Response response;
  std::vector<zmq::message_t> parts;
  Caller caller;                     // reused: the caller of the request being served
  bool served_job = false;           // the request just served went the shard threads' path
  uint64_t refused_routing_ids = 0;  // requests with a routing id bound to another key
  Clock::time_point next_refusal_log;
  // queues.total_bytes() for other threads, sampled by Housekeeping (the queues are this
  // thread's alone).
  std::atomic<uint64_t> queued_reply_bytes{0};

  Clock::time_point next_subscriptions;
  Clock::time_point next_monitor;
  Clock::time_point next_reap;
};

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
    // A plain client that reconnects with its routing id (the C++ client keeps a random one
    // across its sockets) takes over the id from its previous, dead connection, so it keeps
    // its worlds. A CURVE client owns its worlds by its key, and a routing id there must stay
    // with the connection that has it: another key could otherwise take over a live
    // connection's id, and its replies (server/connection_watch.h).
    if (!curve) impl->router.set(zmq::sockopt::router_handover, true);
    if (options.heartbeat_interval.count() > 0) {
      impl->router.set(zmq::sockopt::heartbeat_ivl,
                       static_cast<int>(options.heartbeat_interval.count()));
      impl->router.set(zmq::sockopt::heartbeat_timeout,
                       static_cast<int>(options.heartbeat_timeout.count()));
      impl->router.set(zmq::sockopt::heartbeat_ttl,
                       static_cast<int>(options.heartbeat_timeout.count()));
    }
    impl->watch.Start(context, impl->router, curve);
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
      impl->watch.WatchStream(context, impl->xpub, curve);
      Bind(impl->xpub, options.stream);
      impl->stream_endpoint = LastEndpoint(impl->xpub);
    } catch (const zmq::error_t& e) {
      return p2p::Unavailable(
          fmt::format("cannot bind the stream socket to '{}': {}; pick "
                      "another --stream endpoint",
                      options.stream, e.what()));
    }
  }
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

const std::string& Server::endpoint() const { return impl_->endpoint; }
const std::string& Server::stream_endpoint() const { return impl_->stream_endpoint; }
const WorldService& Server::service() const { return impl_->service; }
const SocketCounts& Server::request_connections() const { return impl_->watch.request_counts(); }
const SocketCounts& Server::stream_connections() const { return impl_->watch.stream_counts(); }
uint64_t Server::queued_reply_bytes() const {
  return impl_->queued_reply_bytes.load(std::memory_order_relaxed);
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
  const std::string_view identity(parts[0].data<char>(), parts[0].size());
  // Envelope = everything before the payload (identity, and a REQ client's empty delimiter).
  const bool req_style = parts.size() == 3 && parts[1].empty();
  if (parts.size() > 2 && !req_style) {
    // Several payload frames: answer the sender, the request is ambiguous.
    service.Reject(pong::v1::ERROR_CODE_MALFORMED,
                   fmt::format("request arrived as {} frames; send one serialized "
                               "pong.v1.Request per message",
                               parts.size() - 1),
                   response);
    queues.Send(identity, /*req_style=*/false, response);
    return true;
  }
  const Caller& from = CallerOf(parts[0], payload);
  watch.Note(identity, zmq_msg_get(payload.handle(), ZMQ_SRCFD), from.client);
  if (!watch.Admit(identity, from.client)) {
    ++refused_routing_ids;
    if (now >= next_refusal_log) {  // at most once a second, so a flood cannot fill the log
      spdlog::warn("refused a request of {} whose routing id is bound to another key ({} so far)",
                   from.client, refused_routing_ids);
      next_refusal_log = now + std::chrono::seconds(1);
    }
    service.RefuseRoutingId(response);
    queues.Send(identity, req_style, response);
    return true;
  }
  size_t queued_replies = 0;
  uint64_t queued_bytes = 0;
  switch (queues.Admit(identity, queued_replies, queued_bytes)) {
    case Admission::kServe:
      break;
    case Admission::kRefuse:
      service.RefusePipelined(payload.data(), payload.size(), queued_replies, queued_bytes,
                              queues.total_bytes(), response);
      queues.Send(identity, req_style, response, /*refusal=*/true);
      return true;
    case Admission::kDrop:
      service.CountDropped();
      return true;
  }
  if (dispatch.sharded() && !dispatch.ServesHere(identity, payload.data(), payload.size())) {
    dispatch.Serve(identity, req_style, from, now, payload.data(), payload.size());
    served_job = true;
    return true;
  }
  if (!dispatch.sharded()) {
    service.HandleBytes(payload.data(), payload.size(), now, from, response);
  } else {
    // ServesHere parsed it.
    service.CountRequest(response);
    service.Handle(dispatch.routed(), now, from, response);
    dispatch.WakeForRealTime(dispatch.routed(), response);
  }
  queues.Send(identity, req_style, response);
  return true;
}

void Server::Impl::ServeFor(Clock::time_point until, bool tick) {
  // Blocking receives only, each with the time left as its timeout. A receive that finds no
  // request costs ZeroMQ two system calls (its fork check and a poll of its mailbox), and a
  // blocking one makes the same check before it waits, so a lock-step client's request costs
  // one receive here, as in a bare ROUTER loop. Housekeeping that falls due cuts the time
  // short, so that it runs on time while requests keep coming.
  auto more_until = until;
  if (!stream_endpoint.empty()) more_until = std::min(more_until, next_subscriptions);
  more_until = std::min(more_until, next_monitor);
  if (!ServeBefore(until, tick)) return;
  for (int served = 1; served < kServeBatch && ServeMore(); ++served) {
    // Queued replies are offered again by the caller's loop.
    if (!queues.empty()) return;
    if (more_until <= Clock::now()) return;
    if (!ServeBefore(more_until, tick && more_until == until)) return;
  }
}

bool Server::Impl::ServeBefore(Clock::time_point until, bool tick) {
  if (!tick) {
    const auto left = std::max(until - Clock::now(), Clock::duration::zero());
    router.set(zmq::sockopt::rcvtimeo,
               static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(left).count()));
    return ServeRequest(zmq::recv_flags::none);
  }
  if (ServeRequest(zmq::recv_flags::dontwait)) return true;
  timer.ArmAt(until);
  zmq::pollitem_t items[] = {{router.handle(), 0, ZMQ_POLLIN, 0},
                             {nullptr, timer.fd(), ZMQ_POLLIN, 0}};
  zmq::poll(items, 2, kMaxWait);
  timer.Clear();
  return (items[0].revents & ZMQ_POLLIN) != 0 && ServeRequest(zmq::recv_flags::dontwait);
}

Clock::time_point Server::Impl::Deadline(Clock::time_point now, Clock::time_point next_tick,
                                         bool retry, bool& tick) {
  auto until = now + kMaxWait;
  if (retry) until = now + kBacklogRetry;
  tick = next_tick < until;
  return tick ? next_tick : until;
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
  return !served_job && dispatch.outstanding() == 0 && !response.has_create_world();
}

void Server::Impl::Housekeeping(Clock::time_point now, bool reap_all) {
  if (!stream_endpoint.empty() && now >= next_subscriptions) {
    sink.ReadSubscriptions();
    next_subscriptions = now + kSubscriptionsEvery;
  }
  if (now >= next_monitor) {
    watch.Reap(now);
    queues.ForgetIdle();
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
  stats.MaybeLog(now);
  queued_reply_bytes.store(queues.total_bytes(), std::memory_order_relaxed);
}

void Server::Impl::RunSingle(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) {
    try {
      auto now = Clock::now();
      // Replies still queued for a connection that closed are dropped first (CURVE).
      if (!queues.empty()) watch.ReadMonitor(now);
      queues.FlushAll();
      bool tick = false;
      const auto until = Deadline(now, service.Tick(now), !queues.empty(), tick);
      ServeFor(until, tick);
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
      // Replies still queued for a connection that closed are dropped first (CURVE).
      if (!queues.empty()) watch.ReadMonitor(now);
      queues.FlushAll();
      // Replies waiting for a full pipe are retried soon; replies waiting for a shard thread
      // are sent when it wakes this thread.
      bool tick = false;
      const auto until = Deadline(now, service.TickShard(0, now), queues.AnyReady(), tick);
      if (dispatch.outstanding() == 0) {
        // No shard thread will report anything: wait in blocking receives, as with one
        // thread, so that a lock-step request costs the same.
        ServeFor(until, tick);
      } else {
        if (tick) timer.ArmAt(until);
        zmq::pollitem_t items[] = {{router.handle(), 0, ZMQ_POLLIN, 0},
                                   {nullptr, dispatch.completions_fd(), ZMQ_POLLIN, 0},
                                   {nullptr, timer.fd(), ZMQ_POLLIN, 0}};
        const auto left = std::max(until - Clock::now(), Clock::duration::zero());
        zmq::poll(items, tick ? 3 : 2,
                  tick ? kMaxWait : std::chrono::ceil<std::chrono::milliseconds>(left));
        if (tick) timer.Clear();
        if ((items[1].revents & ZMQ_POLLIN) != 0) dispatch.TakeCompletions();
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
  s.service.NoteThread(0);  // this thread serves shard 0
  const auto now = Clock::now();
  s.next_subscriptions = now;
  s.next_monitor = now;
  s.next_reap = now + std::chrono::seconds(1);
  if (s.dispatch.sharded()) {
    s.RunSharded(stop);
  } else {
    s.RunSingle(stop);
  }
  s.stats.LogShutdown();
}

}  // namespace pong::server
