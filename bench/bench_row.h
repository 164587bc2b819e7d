#pragma once

// BenchRow: one row of pong-bench's table. A row is a shape (transport, how requests are
// issued, items per request, frame encoding) and a server: the bare ZeroMQ echo of that shape's
// payload sizes, or the project's Step against a pong-server with a number of threads. Every
// project row is compared with the bare row of its shape, measured in the same round.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::bench {

// kInproc: server::Server on an inproc:// socket of pong-bench. kEmbedded: server::EmbeddedServer,
// what bootstrap-agent runs when it is given no --server, over whatever path it takes to its
// clients; its bare row is the inproc echo.
enum class Transport { kTcp, kIpc, kInproc, kEmbedded };

// Whether the project's server of `transport` runs inside pong-bench (no pong-server child).
inline bool InProcess(Transport transport) {
  return transport == Transport::kInproc || transport == Transport::kEmbedded;
}
// The transport of the bare echo a row of `transport` is compared with.
inline Transport BareTransport(Transport transport) {
  return transport == Transport::kEmbedded ? Transport::kInproc : transport;
}

// How round trips are issued: one request at a time and waited for (kLockStep), `depth`
// single-step requests in flight at once, one world each (kPipelined), or one Batch request of
// `k` world-steps at a time (kBatch).
enum class Mode { kLockStep, kPipelined, kBatch };

// kRowDelta: each Step frame is the rows changed since the world's previous frame, drawn by the
// client onto the frame it keeps (lock-step and batch rows only: the pipelined rows read raw
// replies, which hold no previous frame).
enum class Frames { kPacked, kRowRuns, kRowDelta };

// What a project row and its bare row have in common: the payload sizes follow from it.
struct RowShape {
  Transport transport = Transport::kTcp;
  Mode mode = Mode::kLockStep;
  // World-steps per request (kBatch), requests in flight (kPipelined), 1 (kLockStep).
  int k = 1;
  Frames frames = Frames::kPacked;

  // Worlds a project row of this shape steps: k, or 1 for kLockStep.
  int worlds() const { return k; }
  // World-steps each timed round trip carries: k for kBatch, 1 otherwise.
  int items_per_round_trip() const { return mode == Mode::kBatch ? k : 1; }
  bool operator==(const RowShape&) const = default;
};

// The bytes of one round trip of a shape: its request and its reply as serialized pong.v1
// messages (a batch's whole request and reply). The bare row sends and receives these sizes.
struct PayloadSizes {
  uint32_t request_bytes = 0;
  uint32_t reply_bytes = 0;
};

struct BenchRow {
  RowShape shape;
  // nullopt: the bare ZeroMQ echo of the shape. Otherwise the project's Step against a
  // pong-server, with this many server threads (tcp and ipc; 0 = the in-process server's
  // default, the only choice over inproc and embedded).
  std::optional<int> server_threads;
  // A project row over CURVE (tcp and ipc only): the pong-server encrypts and authenticates,
  // the client holds a key it authorized. The bare row of its shape stays plain.
  bool curve = false;
  // A project row against a pong-server serving --metrics (tcp and ipc only): its request
  // path counts what the metrics report (docs/METRICS.md).
  bool metrics = false;

  bool bare() const { return !server_threads.has_value(); }
};

std::string_view Name(Transport transport);
std::string_view Name(Mode mode);
std::string_view Name(Frames frames);
pong::v1::FrameEncoding WireEncoding(Frames frames);

// Parses a name as Name() prints it; kInvalidArgument naming `option` and the valid names.
p2p::Result<Transport> ParseTransport(std::string_view name, std::string_view option);
p2p::Result<Mode> ParseMode(std::string_view name, std::string_view option);
p2p::Result<Frames> ParseFrames(std::string_view name, std::string_view option);

// "tcp batch K=64 packed threads 2" (or "... bare"), for tables and error messages.
std::string Describe(const BenchRow& row);

// Plain connections or CURVE (pong-bench --security).
enum class Security { kPlain, kCurve };
std::string_view Name(Security security);
p2p::Result<Security> ParseSecurity(std::string_view name, std::string_view option);

// pong-server --metrics off or on (pong-bench --metrics).
enum class MetricsMode { kOff, kOn };
std::string_view Name(MetricsMode metrics);
p2p::Result<MetricsMode> ParseMetricsMode(std::string_view name, std::string_view option);

// The rows of a run in table order: for every shape (transports x modes x batch sizes x
// frames, in the order given), its bare row, then its project rows for each of `threads` and
// each of `security` and each of `metrics` (tcp and ipc) or the one plain in-process server
// without metrics (inproc, embedded).
// kPipelined shapes have k = `depth`, kLockStep shapes k = 1, kBatch shapes one per batch size.
std::vector<BenchRow> PlanRows(const std::vector<Transport>& transports,
                               const std::vector<Mode>& modes, const std::vector<int>& batch_sizes,
                               int depth, const std::vector<Frames>& frames,
                               const std::vector<int>& threads,
                               const std::vector<Security>& security,
                               const std::vector<MetricsMode>& metrics);

}  // namespace pong::bench
