#include "server/server.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <google/protobuf/stubs/logging.h>

#include <algorithm>
#include <deque>
#include <set>
#include <unordered_map>
#include <vector>
#include <zmq.hpp>

#include "server/local_endpoint.h"
#include "server/zap_handler.h"

namespace pong::server {
namespace {

constexpr auto kMaxWait = std::chrono::milliseconds(100);
constexpr auto kStatsEvery = std::chrono::seconds(30);
// How often new stream subscriptions are read: a spectator's frames start within this.
constexpr auto kSubscriptionsEvery = std::chrono::milliseconds(10);
// How often queued replies are offered again to clients that do not read them.
constexpr auto kBacklogRetry = std::chrono::milliseconds(1);

// What became of a reply offered to the request socket.
enum class SendResult { kSent, kPipeFull, kClientGone };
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

// A reply the request socket could not take yet because its client's pipe is full.
struct QueuedReply {
  bool req_style;  // a REQ client: an empty delimiter frame goes before the payload
  bool refusal;    // a RESOURCE_EXHAUSTED answer to a request over the pipelining limit
  std::string payload;
};

// The replies queued for one client, oldest first. Replies and refusals are bounded apart:
// replies by max_pipelined_requests and max_queued_bytes (beyond them requests are refused),
// refusals by max_queued_bytes of their own (beyond it requests are dropped unanswered,
// counted in ListWorlds' dropped), so a client that sends forever without reading cannot grow
// the server's memory without bound.
struct Backlog {
  std::deque<QueuedReply> replies;
  size_t answers = 0;  // replies that are not refusals
  uint64_t bytes = 0;  // of those replies
  uint64_t refusal_bytes = 0;
};

// Publishes on an XPUB socket and tracks which topics have subscribers, so frames are only
// built for worlds someone watches. XPUB passes a topic's first subscribe and last unsubscribe.
class XpubSink final : public StreamSink {
 public:
  explicit XpubSink(zmq::socket_t* socket) : socket_(socket) {}

  bool Wants(std::string_view topic) override {
    if (socket_ == nullptr || topics_.empty()) return false;
    return std::any_of(topics_.begin(), topics_.end(),
                       [&](const std::string& t) { return topic.starts_with(t); });
  }

  void Publish(std::string_view topic, const pong::v1::StreamFrame& frame) override {
    frame.SerializeToString(&buffer_);
    // Non-blocking: a slow spectator loses frames (PUB semantics), the server never waits.
    socket_->send(zmq::buffer(topic), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    socket_->send(zmq::buffer(buffer_), zmq::send_flags::dontwait);
  }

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

 private:
  zmq::socket_t* socket_;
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

}  // namespace

struct Server::Impl {
  Impl(zmq::context_t& context, const ServerOptions& opts)
      : options(opts),
        router(context, zmq::socket_type::router),
        xpub(context, zmq::socket_type::xpub),
        sink(opts.stream.empty() ? nullptr : &xpub),
        service(opts.service, &sink) {}

  // Receives and answers one request; `flags` none = wait up to the socket's receive timeout.
  // False when no request came.
  bool ServeRequest(zmq::recv_flags flags);
  // Sends `response` to the client of `envelope`, or queues it behind that client's earlier
  // replies when its pipe is full. `refusal`: the response refuses a pipelined request.
  void Reply(std::vector<zmq::message_t>& envelope, bool refusal = false);
  // Who sent the request whose envelope starts with `identity` and whose payload is `payload`.
  const Caller& CallerOf(const zmq::message_t& identity, zmq::message_t& payload);
  // Sends one reply without blocking.
  SendResult TrySend(const std::string& identity, bool req_style, const std::string& payload);
  // Offers queued replies again, in order; drops (and counts) those of clients that are gone.
  void FlushBacklogs();

  ServerOptions options;
  std::unique_ptr<ZapHandler> zap;  // CURVE only; before the sockets, so it outlives them
  zmq::socket_t router;
  zmq::socket_t xpub;
  XpubSink sink;
  WorldService service;
  std::string endpoint;
  std::string stream_endpoint;
  pong::v1::Response response;
  std::string out;
  std::vector<zmq::message_t> parts;
  // Keyed by the client's routing identity; only clients with replies queued have an entry.
  std::unordered_map<std::string, Backlog> backlogs;
  Caller caller;  // reused: the caller of the request being served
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
    // A client that reconnects with its routing id (the C++ client keeps a random one across
    // its sockets) takes over the id from its previous, dead connection, so it keeps its worlds.
    impl->router.set(zmq::sockopt::router_handover, true);
    impl->router.bind(options.bind);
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
      impl->xpub.bind(options.stream);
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

SendResult Server::Impl::TrySend(const std::string& identity, bool req_style,
                                 const std::string& payload) {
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
  router.send(zmq::buffer(payload), zmq::send_flags::dontwait);
  return SendResult::kSent;
}

void Server::Impl::Reply(std::vector<zmq::message_t>& envelope, bool refusal) {
  response.SerializeToString(&out);
  std::string identity = envelope[0].to_string();
  const bool req_style = envelope.size() == 2;
  auto queued = backlogs.find(identity);
  if (queued == backlogs.end()) {
    const SendResult sent = TrySend(identity, req_style, out);
    if (sent == SendResult::kSent) return;
    if (sent == SendResult::kClientGone) {
      service.CountDropped();  // the client left before its reply
      return;
    }
    queued = backlogs.emplace(std::move(identity), Backlog{}).first;
  }
  Backlog& backlog = queued->second;
  if (refusal) {
    backlog.refusal_bytes += out.size();
  } else {
    ++backlog.answers;
    backlog.bytes += out.size();
  }
  backlog.replies.push_back(QueuedReply{req_style, refusal, out});
}

void Server::Impl::FlushBacklogs() {
  for (auto it = backlogs.begin(); it != backlogs.end();) {
    Backlog& backlog = it->second;
    while (!backlog.replies.empty()) {
      const QueuedReply& front = backlog.replies.front();
      const SendResult sent = TrySend(it->first, front.req_style, front.payload);
      if (sent == SendResult::kPipeFull) break;
      if (sent == SendResult::kClientGone) {
        spdlog::debug("dropping {} replies queued for a client that is gone",
                      backlog.replies.size());
        service.CountDropped(backlog.replies.size());
        backlog.replies.clear();
        break;
      }
      if (front.refusal) {
        backlog.refusal_bytes -= front.payload.size();
      } else {
        --backlog.answers;
        backlog.bytes -= front.payload.size();
      }
      backlog.replies.pop_front();
    }
    it = backlog.replies.empty() ? backlogs.erase(it) : std::next(it);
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

bool Server::Impl::ServeRequest(zmq::recv_flags flags) {
  parts.clear();
  // One whole multipart message: [identity, (empty delimiter)?, payload].
  while (true) {
    zmq::message_t part;
    // ZeroMQ delivers the parts of a message together, so only the first can be missing.
    if (!router.recv(part, parts.empty() ? flags : zmq::recv_flags::dontwait)) return false;
    const bool more = part.more();
    parts.push_back(std::move(part));
    if (!more) break;
  }
  const auto now = Clock::now();
  if (parts.size() < 2) {  // no identity: cannot happen on ROUTER, but never trust it
    service.CountDropped();
    return true;
  }
  const zmq::message_t& payload = parts.back();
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
  if (auto queued = backlogs.empty() ? backlogs.end() : backlogs.find(parts[0].to_string());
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
  service.HandleBytes(payload.data(), payload.size(), now, CallerOf(parts[0], parts.back()),
                      response);
  parts.pop_back();
  Reply(parts);
  return true;
}

void Server::Run(const std::atomic<bool>& stop) {
  Impl& s = *impl_;
  spdlog::info(
      "{} serving requests on {}{}", s.options.service.server_name, s.endpoint,
      s.stream_endpoint.empty() ? "" : fmt::format(", streaming frames on {}", s.stream_endpoint));
  auto next_subscriptions = Clock::now();
  auto next_reap = Clock::now() + std::chrono::seconds(1);
  auto next_stats = Clock::now() + kStatsEvery;
  uint64_t last_requests = 0;
  while (!stop.load(std::memory_order_relaxed)) {
    try {
      auto now = Clock::now();
      s.FlushBacklogs();
      const auto next_tick = s.service.Tick(now);
      auto wait = kMaxWait;
      if (next_tick != Clock::time_point::max()) {
        wait = std::clamp(std::chrono::duration_cast<std::chrono::milliseconds>(next_tick - now),
                          std::chrono::milliseconds(0), kMaxWait);
      }
      if (!s.backlogs.empty()) wait = std::min<std::chrono::milliseconds>(wait, kBacklogRetry);
      // Wait in a blocking receive on the request socket, with the time to the next tick as
      // its timeout: one system call per request, which matters because a lock-step step is
      // one round trip.
      s.router.set(zmq::sockopt::rcvtimeo, static_cast<int>(wait.count()));
      if (s.ServeRequest(zmq::recv_flags::none)) {
        // Then what else is queued, a bounded batch so real-time ticks are never starved.
        for (int i = 1; i < 256 && s.ServeRequest(zmq::recv_flags::dontwait); ++i) {
        }
      }
      now = Clock::now();
      if (!s.stream_endpoint.empty() && now >= next_subscriptions) {
        zmq::message_t msg;
        while (s.xpub.recv(msg, zmq::recv_flags::dontwait)) s.sink.OnSubscription(msg);
        next_subscriptions = now + kSubscriptionsEvery;
      }
      if (now >= next_reap) {
        s.service.ReapIdle(now);
        next_reap = now + std::chrono::seconds(1);
      }
      if (now >= next_stats) {
        const auto& st = s.service.stats();
        if (st.requests != last_requests) {
          spdlog::info("{} worlds open; {} requests, {} steps, {} errors, {} dropped so far",
                       s.service.open_worlds(), st.requests, st.steps, st.errors, st.dropped);
          last_requests = st.requests;
        }
        next_stats = now + kStatsEvery;
      }
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;  // a signal: the stop flag decides
      spdlog::error("transport error, continuing: {}", e.what());
    } catch (const std::exception& e) {
      spdlog::error("unexpected error, continuing: {}", e.what());
    }
  }
  spdlog::info("shutting down: {} worlds open, {} requests served, {} steps",
               s.service.open_worlds(), s.service.stats().requests, s.service.stats().steps);
}

}  // namespace pong::server
