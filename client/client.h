#pragma once

// The C++ client of the pong.v1 protocol: one connection (a ZeroMQ DEALER socket) to one
// pong-server, used by the agent and every tool.
//
// Every call has a timeout (ClientOptions::timeout_ms) and returns a Status/Result: when
// nothing answers, the error is kUnavailable and names the endpoint. Server-side errors come
// back with the server's message and a mapped StatusCode. A Client is move-only and not
// thread-safe: use one per thread (each job of an experiment has its own).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "common/bit_frame.h"
#include "common/status.h"
#include "pong/v1/pong.pb.h"

namespace zmq {
class context_t;
}

namespace pong::client {

// The three actions, in the protocol's index order (wire value = index + 1).
enum class Action : uint8_t { kUp = 0, kDown = 1, kSteady = 2 };
inline constexpr int kNumActions = 3;

struct ClientOptions {
  // Per-request receive timeout, milliseconds. After it the call fails with kUnavailable.
  int timeout_ms = 5000;
  // A ZeroMQ context to share (required for inproc:// endpoints served in-process, e.g. the
  // embedded server); nullptr = the client owns its own context.
  zmq::context_t* context = nullptr;
  // Sent in the handshake, shown in the server's log.
  std::string client_name = "pong-client";
};

// One frame and the step outcome that produced it. `frame` is always decoded to PACKED_BITS
// layout (common/bit_frame.h) whatever the wire encoding.
struct Observation {
  uint64_t world_id = 0;
  p2p::BitFrame frame;
  double reward = 0;
  bool terminated = false;
  bool truncated = false;
  uint32_t episode = 0;
  uint32_t step = 0;

  bool episode_over() const { return terminated || truncated; }
};

// Decodes a wire frame into `out` (reusing its buffer). kInvalidArgument when the data size
// does not match width x height for the encoding.
p2p::Status DecodeFrame(const pong::v1::Frame& wire, p2p::BitFrame& out);

// The frame as a width x height CV_8UC1 matrix holding 0/`on_value` (1 or 255). Copies.
cv::Mat ToMat(const p2p::BitFrame& frame, uint8_t on_value = 255);

class Client {
 public:
  // Connects to `endpoint` (tcp://host:port, ipc://..., inproc://...) and performs the
  // handshake. kUnavailable "server unavailable at ENDPOINT ..." when nothing answers within
  // the timeout; the server's error (e.g. version mismatch) otherwise.
  static p2p::Result<Client> Connect(const std::string& endpoint, ClientOptions options = {});

  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;
  ~Client();

  // The handshake reply (server name, capabilities, encodings, size limit).
  const pong::v1::HandshakeReply& server_info() const;
  const std::string& endpoint() const;

  // Creates a world with `overrides` on the default config (unset fields = defaults).
  p2p::Result<pong::v1::WorldSpec> CreateWorld(
      const pong::v1::WorldConfig& overrides, uint64_t seed,
      pong::v1::FrameEncoding encoding = pong::v1::FRAME_ENCODING_PACKED_BITS,
      double tick_rate_hz = 0);
  // Starts a new episode (reseeding first when `seed` is set); returns its first frame.
  p2p::Result<Observation> Reset(uint64_t world_id, std::optional<uint64_t> seed = std::nullopt);
  // Takes one step. The returned Observation reuses nothing; use the overload below on hot
  // paths to decode into an existing Observation without allocating.
  p2p::Result<Observation> Step(uint64_t world_id, Action action);
  p2p::Status Step(uint64_t world_id, Action action, Observation& out);
  p2p::Status CloseWorld(uint64_t world_id);
  p2p::Result<pong::v1::ListWorldsReply> ListWorlds();
  // Ground truth (servers started with --ground-truth only). For tests and tools, never the
  // agent.
  p2p::Result<pong::v1::GroundTruth> GetGroundTruth(uint64_t world_id);

  // Low level: sends `request` (its request_id is assigned here and returned) without waiting,
  // so callers can pipeline several requests and then Receive() the replies in order.
  p2p::Result<uint64_t> Send(pong::v1::Request& request);
  // Waits up to the timeout for the next reply.
  p2p::Result<pong::v1::Response> Receive();
  // Send + Receive, checking the echoed id and turning an Error reply into a Status.
  p2p::Result<pong::v1::Response> Call(pong::v1::Request& request);

 private:
  struct Impl;
  explicit Client(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Maps a wire error to a Status, keeping the server's message.
p2p::Status StatusFromError(const pong::v1::Error& error);

// Subscribes to the frame stream of one world (or every world when world_id is nullopt) at a
// server's stream endpoint (PUB, default tcp://127.0.0.1:5556).
class StreamSubscriber {
 public:
  static p2p::Result<StreamSubscriber> Connect(const std::string& stream_endpoint,
                                               std::optional<uint64_t> world_id,
                                               zmq::context_t* context = nullptr);
  StreamSubscriber(StreamSubscriber&&) noexcept;
  StreamSubscriber& operator=(StreamSubscriber&&) noexcept;
  ~StreamSubscriber();

  // The next streamed frame, or nullopt when none arrives within timeout_ms.
  std::optional<pong::v1::StreamFrame> Next(int timeout_ms);

 private:
  struct Impl;
  explicit StreamSubscriber(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::client
