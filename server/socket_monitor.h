#pragma once

// SocketMonitor: the ZeroMQ socket monitor (zmq_socket_monitor) of one of the server's
// sockets. It reports the connections that closed (for server/connection_tracker.h) and the
// handshakes that failed, which ZeroMQ tells no one else of: on a CURVE server a plain client
// (a mechanism mismatch), a client that has another --server-public-key than this server's
// (its HELLO does not decrypt), a client key the ZAP handler refused, and on any server bytes
// that are not ZMTP or a connection closed during its handshake (which is also how a client of
// the other mechanism may show: both ends compare the mechanisms, and the first to see the
// mismatch closes). It logs each failure at warn (a ZAP refusal is logged by
// server/zap_handler.h, with the key and the client's address, which the monitor does not
// see), at most one line a second for each kind with the count of those it did not log, and
// counts every one.
//
// It also reports every connection accepted and closed (for the connection metrics).
//
// A socket has one monitor in libzmq (a second zmq_socket_monitor replaces the first), so
// this is the only one of its socket. Not thread-safe: the transport's thread reads it.

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

namespace zmq {
class context_t;
class socket_t;
}  // namespace zmq

namespace pong::server {

// Why a handshake failed: a plain client of a CURVE server or the reverse (kMechanism), another
// server public key (kServerKey), bytes that are not ZMTP (kProtocol), a client key the ZAP
// handler refused (kAuth), a connection closed during its handshake (kLost).
enum class HandshakeFailure { kMechanism, kServerKey, kProtocol, kAuth, kLost };
inline constexpr int kHandshakeFailures = 5;
// "mechanism", "server_key", "protocol", "auth", "lost".
std::string_view Name(HandshakeFailure failure);

// What a monitor reported, added to by SocketMonitor::Read.
struct SocketEvents {
  std::vector<int> closed;  // the descriptor of each connection that closed
  uint64_t accepted = 0;    // connections accepted
  std::array<uint64_t, kHandshakeFailures> failed{};  // failed handshakes by HandshakeFailure
};

class SocketMonitor {
 public:
  // Monitors `socket` (borrowed; outlives the monitor) of `context`: its accepted and closed
  // connections and its failed handshakes. `curve`: whether the socket is a CURVE server (the
  // log's advice differs). Throws zmq::error_t when libzmq refuses.
  SocketMonitor(zmq::context_t& context, zmq::socket_t& socket, bool curve);
  ~SocketMonitor();
  SocketMonitor(const SocketMonitor&) = delete;
  SocketMonitor& operator=(const SocketMonitor&) = delete;

  // Reads the events queued into `events` and logs the failed handshakes. Returns how many
  // handshakes failed.
  uint64_t Read(SocketEvents& events);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::server
