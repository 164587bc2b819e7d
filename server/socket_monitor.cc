#include "server/socket_monitor.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <atomic>
#include <cstring>
#include <string>
#include <zmq.hpp>

namespace pong::server {
namespace {

using Clock = std::chrono::steady_clock;

// Failed handshakes of each kind are logged at most once per kHandshakeLogEvery.
using Failure = HandshakeFailure;
constexpr auto kHandshakeLogEvery = std::chrono::seconds(1);

Failure Classify(uint16_t event, int32_t value) {
  if (event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) return Failure::kAuth;
  if (event == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL) return Failure::kLost;
  if (value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH) return Failure::kMechanism;
  if (value == ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC) return Failure::kServerKey;
  return Failure::kProtocol;
}

// The log line of a failed handshake of `kind` on `endpoint`: why it failed and what the
// client should do.
std::string Explain(Failure kind, int32_t value, const std::string& endpoint, bool curve) {
  switch (kind) {
    case Failure::kMechanism:
      return fmt::format(
          "refused a connection on {}: {}", endpoint,
          curve ? "a plain client (no CURVE keys): this server admits CURVE clients only; give "
                  "the client --server-public-key (this server's PREFIX.pub) and "
                  "--client-secret-key (its own PREFIX.key, authorized with --authorized-keys)"
                : "a CURVE client: this server is plain; drop the client's --server-public-key "
                  "and --client-secret-key, or start the server with --curve-secret-key and "
                  "--authorized-keys");
    case Failure::kServerKey:
      return fmt::format(
          "refused a connection on {}: a CURVE client with another --server-public-key than "
          "this server's (its handshake does not decrypt with this server's key; the public "
          "key is logged at start): give it this server's PREFIX.pub",
          endpoint);
    case Failure::kProtocol:
      return fmt::format(
          "refused a connection on {}: a ZMTP protocol error (code 0x{:08x}): the peer is not "
          "a pong.v1 ZeroMQ client, or its bytes were corrupted",
          endpoint, static_cast<uint32_t>(value));
    case Failure::kLost:
      // Both ends compare the mechanisms, and the one that finds the mismatch first closes:
      // so a plain client of a CURVE server (or a CURVE client of a plain one) may show here.
      return fmt::format(
          "a connection on {} closed during its handshake ({}): {} does so when it sees this "
          "server's greeting first, or the peer left",
          endpoint, std::strerror(value),
          curve ? "a plain client (no CURVE keys)" : "a CURVE client");
    case Failure::kAuth:  // logged by the ZAP handler, with the key and the address
      break;
  }
  return {};
}

constexpr int kHandshakeEvents = ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
                                 ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                                 ZMQ_EVENT_HANDSHAKE_FAILED_AUTH;

}  // namespace

std::string_view Name(HandshakeFailure failure) {
  static constexpr std::array<std::string_view, kHandshakeFailures> kNames = {
      "mechanism", "server_key", "protocol", "auth", "lost"};
  return kNames[static_cast<size_t>(failure)];
}

struct SocketMonitor::Impl {
  Impl(zmq::context_t& context, bool curve_server)
      : pair(context, zmq::socket_type::pair), curve(curve_server) {}

  // Logs a failure of `kind` (not kAuth), or counts it as not logged when one of its kind
  // was logged less than kHandshakeLogEvery ago.
  void Log(Failure kind, int32_t value, const std::string& endpoint, Clock::time_point now);

  zmq::socket_t pair;
  const bool curve;
  struct Logged {
    Clock::time_point at;
    uint64_t since = 0;  // failures of the kind not logged since `at`
  };
  std::array<Logged, kHandshakeFailures> logged{};
};

void SocketMonitor::Impl::Log(Failure kind, int32_t value, const std::string& endpoint,
                              Clock::time_point now) {
  Logged& last = logged[static_cast<size_t>(kind)];
  if (last.at != Clock::time_point() && now - last.at < kHandshakeLogEvery) {
    ++last.since;
    return;
  }
  const std::string more =
      last.since == 0
          ? std::string()
          : fmt::format(" ({} more like it since the last such line, not logged)", last.since);
  spdlog::warn("{}{}", Explain(kind, value, endpoint, curve), more);
  last = {now, 0};
}

SocketMonitor::SocketMonitor(zmq::context_t& context, zmq::socket_t& socket, bool curve)
    : impl_(std::make_unique<Impl>(context, curve)) {
  static std::atomic<int> monitors{0};
  const std::string address = fmt::format("inproc://pong-server-monitor-{}", monitors++);
  const int events = kHandshakeEvents | ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED;
  if (zmq_socket_monitor(socket.handle(), address.c_str(), events) != 0) throw zmq::error_t();
  impl_->pair.connect(address);
}

SocketMonitor::~SocketMonitor() = default;

uint64_t SocketMonitor::Read(SocketEvents& events) {
  uint64_t failed = 0;
  zmq::message_t event;
  zmq::message_t endpoint;
  while (impl_->pair.recv(event, zmq::recv_flags::dontwait)) {
    // An event is two frames: a 16-bit event id and a 32-bit value (the descriptor of a
    // closed connection, or why a handshake failed), then the socket's endpoint.
    if (event.more()) (void)impl_->pair.recv(endpoint);
    if (event.size() < 6) continue;
    uint16_t id;
    int32_t value;
    std::memcpy(&id, event.data(), sizeof(id));
    std::memcpy(&value, static_cast<const char*>(event.data()) + sizeof(id), sizeof(value));
    if (id == ZMQ_EVENT_DISCONNECTED) {
      events.closed.push_back(value);
    } else if (id == ZMQ_EVENT_ACCEPTED) {
      ++events.accepted;
    } else if ((id & kHandshakeEvents) != 0) {
      ++failed;
      const Failure kind = Classify(id, value);
      ++events.failed[static_cast<size_t>(kind)];
      if (kind != Failure::kAuth) impl_->Log(kind, value, endpoint.to_string(), Clock::now());
    }
  }
  return failed;
}

}  // namespace pong::server
