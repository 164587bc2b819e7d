#include "server/connection_watch.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace pong::server {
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

// Adds what a monitor reported to `counts` and clears it but for its closed connections;
// returns the failed handshakes.
uint64_t Count(SocketEvents& events, SocketCounts& counts) {
  uint64_t failed = 0;
  counts.accepted.fetch_add(events.accepted, std::memory_order_relaxed);
  counts.closed.fetch_add(events.closed.size(), std::memory_order_relaxed);
  for (size_t kind = 0; kind < events.failed.size(); ++kind) {
    counts.failed[kind].fetch_add(events.failed[kind], std::memory_order_relaxed);
    failed += events.failed[kind];
  }
  events.accepted = 0;
  events.failed = {};
  return failed;
}

}  // namespace

ConnectionWatch::ConnectionWatch(std::chrono::milliseconds grace, bool bind_keys,
                                 WorldService& service, ReplyQueues& queues)
    : service_(service), queues_(queues), grace_(grace), bind_keys_(bind_keys), tracker_(grace) {}

void ConnectionWatch::Start(zmq::context_t& context, zmq::socket_t& router, bool curve) {
  monitor_ = std::make_unique<SocketMonitor>(context, router, curve);
}

void ConnectionWatch::WatchStream(zmq::context_t& context, zmq::socket_t& xpub, bool curve) {
  stream_monitor_ = std::make_unique<SocketMonitor>(context, xpub, curve);
}

ConnectionWatch::~ConnectionWatch() = default;

void ConnectionWatch::ReadMonitor(Clock::time_point now) {
  if (monitor_ == nullptr) return;
  events_.closed.clear();
  monitor_->Read(events_);
  uint64_t failed = Count(events_, request_counts_);
  if (stream_monitor_ != nullptr) {
    stream_events_.closed.clear();
    stream_monitor_->Read(stream_events_);
    failed += Count(stream_events_, stream_counts_);
  }
  if (failed > 0) service_.CountFailedHandshakes(failed);
  for (const int fd : events_.closed) {
    const auto closed = tracker_.OnDisconnected(fd, now);
    noted_fd_ = -1;
    // Nothing queued for this connection may reach the next one with its routing id.
    if (closed && bind_keys_) queues_.Drop(*closed);
  }
}

void ConnectionWatch::Note(std::string_view identity, int fd, const std::string& client) {
  if (!tracking() || fd < 0) return;
  // The tracker knows this connection from its previous request, and nothing closed since.
  if (fd == noted_fd_ && identity == noted_identity_) return;
  // A new descriptor for this routing id may be one the kernel reused after another
  // connection closed: that close's event is already queued, and is read first.
  if (tracker_.Rebinds(identity, fd)) ReadMonitor(Clock::now());
  tracker_.OnMessage(identity, fd, client);
  noted_identity_.assign(identity);
  noted_fd_ = fd;
}

bool ConnectionWatch::Admit(std::string_view identity, const std::string& client) {
  if (!bind_keys_) return true;
  const auto it = bindings_.find(identity);
  if (it == bindings_.end()) {
    bindings_.emplace(std::string(identity), client);
    return true;
  }
  return it->second == client;
}

void ConnectionWatch::Reap(Clock::time_point now) {
  if (monitor_ == nullptr) return;
  ReadMonitor(now);
  if (grace_.count() <= 0) return;
  for (const std::string& client : tracker_.TakeExpired(now)) {
    // The client's routing ids are free for other keys once its worlds are gone.
    std::erase_if(bindings_, [&](const auto& binding) { return binding.second == client; });
    const size_t closed = service_.CloseWorldsOf(client);
    if (closed > 0) {
      spdlog::info("closed {} worlds of {}: its connections closed {} s ago", closed,
                   Printable(client), std::chrono::duration<double>(grace_).count());
    }
  }
}

}  // namespace pong::server
