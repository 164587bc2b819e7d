#pragma once

// EchoServer: the bare transport the project's rows are compared with. A ZeroMQ ROUTER on a
// thread of this process answers each single-frame request from a DEALER with one reply of the
// size the request asks for (its first 4 bytes, little-endian), written once from a buffer as
// any server writes its reply. No protobuf, no world: what remains is ZeroMQ's cost for the
// same payload sizes.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <thread>

#include <zmq.hpp>

#include "pong/common/status.h"

namespace pong::bench {

class EchoServer {
 public:
  // Binds at `endpoint` (tcp://127.0.0.1:* picks a free port) in `context`, which is borrowed
  // and must outlive the server, and serves on a new thread, spinning `busy_poll_us` on
  // non-blocking receives before each blocking one (0: none). kUnavailable when the bind fails.
  static p2p::Result<std::unique_ptr<EchoServer>> Start(zmq::context_t& context,
                                                        const std::string& endpoint,
                                                        int busy_poll_us = 0);
  // Stops serving (within 100 ms) and joins the thread.
  ~EchoServer();
  EchoServer(const EchoServer&) = delete;
  EchoServer& operator=(const EchoServer&) = delete;

  // The endpoint bound, wildcard port resolved.
  const std::string& endpoint() const { return endpoint_; }

  // Fills `request` (at least 4 bytes) as a request for a reply of `reply_bytes` bytes.
  static void WriteRequest(uint32_t reply_bytes, std::span<uint8_t> request);

 private:
  EchoServer(zmq::socket_t router, int busy_poll_us);
  // The next message part into `part`, spinning first when busy-polling; false on a timeout.
  bool Receive(zmq::message_t& part);
  void Serve();

  zmq::socket_t router_;
  std::string endpoint_;
  std::chrono::microseconds busy_poll_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace pong::bench
