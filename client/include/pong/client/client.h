#pragma once

// Client: the C++ client of the pong.v1 protocol, one connection to one pong-server, used by
// the agent and every tool. Its calls are typed (worlds, observations, actions); raw requests
// for tools and tests go through pong/client/request_channel.h, a server's frame stream through
// pong/client/stream_subscriber.h.
//
// Every call has a timeout (ClientOptions::timeout_ms) and returns a Status/Result: when
// nothing answers, the error is kUnavailable and names the endpoint. Server-side errors come
// back with the server's message and a mapped StatusCode (pong/client/server_error.h). A Client is
// move-only and not thread-safe: use one per thread (each job of an experiment has its own).

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pong/client/action.h"
#include "pong/client/batch.h"
#include "pong/client/context.h"
#include "pong/client/observation.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class Connection;
class RequestChannel;

struct ClientOptions {
  // Per-request receive timeout, milliseconds (> 0). After it the call fails with kUnavailable.
  int timeout_ms = 5000;
  // The context to connect in: the one an in-process server bound its inproc:// endpoint in
  // (embedded/embedded_server.h). nullopt = a context of the client's own.
  std::optional<Context> context = std::nullopt;
  // Sent in the handshake, shown in the server's log.
  std::string client_name = "pong-client";
  // CURVE (encrypted, authenticated; docs/SECURITY.md): the server's public key and this
  // client's secret key, Z85 text (LoadCurveKeys reads pong-keygen's files). Both empty = a
  // plain connection. A server that refuses the keys looks unreachable: calls fail after the
  // timeout with "authentication failed or server unreachable at ENDPOINT ...".
  std::string server_public_key{};
  std::string client_secret_key{};
  // Busy-poll (0 = off): over a ZeroMQ socket, each wait for a reply first spins this many
  // microseconds on non-blocking receives before it blocks. It can lower a lock-step round
  // trip where the server answers within the spin and a core is free to spin on
  // (docs/PERFORMANCE.md, "Busy-poll"), and costs a core meanwhile. The replies are the same.
  int busy_poll_us = 0;
};

// Reads the key files given as --server-public-key and --client-secret-key into `options`
// (both empty = plain; one without the other is kInvalidArgument, as is a file with no key).
p2p::Status LoadCurveKeys(const std::string& server_public_key_file,
                          const std::string& client_secret_key_file, ClientOptions& options);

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
  // The same into `out`, reusing its storage like Step below. On error `out` is unchanged.
  p2p::Status Reset(uint64_t world_id, std::optional<uint64_t> seed, Observation& out);
  // Takes one step and returns a new Observation.
  p2p::Result<Observation> Step(uint64_t world_id, Action action);
  // The hot path: takes one step into `out`, reusing its storage. A PACKED_BITS frame is not
  // copied after the reply is parsed (Observation::Take). On error `out` is unchanged.
  p2p::Status Step(uint64_t world_id, Action action, Observation& out);
  p2p::Status CloseWorld(uint64_t world_id);
  // This client's worlds, or every client's with `all_clients` (an operator's request; see
  // pong.v1.ListWorlds), and the server's statistics.
  p2p::Result<pong::v1::ListWorldsReply> ListWorlds(bool all_clients = false);
  // Ground truth (servers started with --ground-truth only). For tests and tools, never the
  // agent.
  p2p::Result<pong::v1::GroundTruth> GetGroundTruth(uint64_t world_id);

  // Batches (pong/client/batch.h; servers with capability "batch"). Sends `items` as one Batch
  // request and waits for its reply: `results` is resized to items.size() and results[i]
  // answers items[i], its observation's storage reused from the previous call. The Status
  // fails only when the whole request failed (transport, timeout, the server refused the
  // batch: over HandshakeReply.max_batch_items, kInvalidArgument, or a reply too large,
  // kResourceExhausted); each item's own error is in its result. kFailedPrecondition while
  // batches sent with SendBatch are in flight.
  p2p::Status RunBatch(std::span<const BatchItem> items, std::vector<BatchResult>& results);
  // Several batches in flight: SendBatch sends one without waiting; ReceiveBatch waits for the
  // reply to the oldest one sent and not yet received (matched by request id) and reads it as
  // RunBatch does. While batches are in flight the other calls fail with kFailedPrecondition
  // (their replies would come after the batches'). A timeout in ReceiveBatch replaces the
  // socket (the Lazy Pirate rule), so every batch in flight is then lost. The server queues
  // at most HandshakeReply.max_pipelined_requests unread replies; beyond, a batch fails with
  // kResourceExhausted unexecuted.
  p2p::Status SendBatch(std::span<const BatchItem> items);
  p2p::Status ReceiveBatch(std::vector<BatchResult>& results);
  size_t batches_in_flight() const;

 private:
  friend class RequestChannel;
  struct Impl;
  explicit Client(std::unique_ptr<Impl> impl);
  Connection& connection();
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::client
