#pragma once

// Where a bootstrap-agent command's clients connect: the --server endpoints given on the
// command line, or, when there are none, a pong-server embedded in this process
// (embedded/embedded_server.h; so the one-command demo needs no second terminal), called
// directly by each client or, with --embedded-transport socket, reached over inproc://.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/flags/curve_key_flags.h"
#include "embedded/embedded_server.h"
#include "pong/client/client.h"
#include "pong/common/status.h"

namespace bootstrap::cli {

// The key flags of a command with --server: client/flags/curve_key_flags.h.
using pong::client::AddCurveKeyFlags;
using pong::client::CurveKeyFiles;

// Adds --embedded-transport (in-process, the default, or socket), filling `transport`, to a
// command with --server: how the clients reach the embedded server, to compare the two.
void AddEmbeddedTransportFlag(CLI::App& command, pong::server::EmbeddedTransport& transport);

// --frames: how a command's worlds send their frames (pong.v1.FrameEncoding). Results do not
// depend on it.
enum class FramesChoice {
  kAuto,      // packed for the embedded server; row-delta, else row-runs, for --server endpoints
  kPacked,    // PACKED_BITS, 7,500 B a frame
  kRowRuns,   // ROW_RUNS, about 400 B a frame
  kRowDelta,  // ROW_DELTA, the rows that changed since the world's previous frame
};
// Adds --frames (auto, the default, packed, row-runs or row-delta), filling `frames`.
void AddFramesFlag(CLI::App& command, FramesChoice& frames);

class ServerPool {
 public:
  // `servers` empty = start an embedded server, reached by `embedded`; otherwise connect to
  // each endpoint on demand, over CURVE with the keys in `key_files` when set
  // (kInvalidArgument if they do not read). `truth_served`: the embedded server serves the
  // worlds' true state (experiment iteration's reference arm; --server endpoints need
  // pong-server --ground-truth for it).
  static p2p::Result<ServerPool> Open(
      const std::vector<std::string>& servers, const CurveKeyFiles& key_files = {},
      int timeout_ms = 5000,
      pong::server::EmbeddedTransport embedded = pong::server::EmbeddedTransport::kInProcess,
      bool truth_served = false);
  ServerPool(ServerPool&&) noexcept;
  ServerPool& operator=(ServerPool&&) noexcept;
  ~ServerPool();  // stops the embedded server, if any

  // The encoding `frames` stands for on these servers, `server` the handshake of the one the
  // worlds are created on (nullptr: not known). Auto is PACKED_BITS for the embedded server,
  // whose frames are not copied over a socket (the direct calls hand a packed frame on without
  // a copy; an inproc:// socket copies 7,500 B in memory, cheaper than encoding and decoding
  // runs), and for endpoints ROW_DELTA where `server` lists it (a few rows a frame, drawn onto
  // the world's previous frame), else ROW_RUNS, 18x fewer bytes than packed through the kernel
  // and the network (docs/PERFORMANCE.md).
  pong::v1::FrameEncoding Encoding(FramesChoice frames,
                                   const pong::v1::HandshakeReply* server = nullptr) const;
  // Number of servers (1 for the embedded one).
  size_t size() const;
  // The endpoint of server i, for messages ("embedded" servers show their inproc address).
  const std::string& endpoint(size_t i) const;
  // A new client of server i, its calls timing out after `timeout_ms` (nullopt = the pool's
  // timeout; shorter for a probe). Thread-safe: each worker thread connects its own client.
  p2p::Result<pong::client::Client> Connect(size_t i, const std::string& client_name,
                                            std::optional<int> timeout_ms = std::nullopt) const;

 private:
  struct Impl;
  explicit ServerPool(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace bootstrap::cli
