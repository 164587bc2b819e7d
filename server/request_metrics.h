#pragma once

// RequestMetrics: what pong-server --metrics reports of its request path (docs/METRICS.md):
// requests started and handled by type and error code, the time from a request's arrival to
// its reply by type, and the CPU time of each serving thread. It is written where requests are
// served, with relaxed atomics and no lock or allocation: one Slot per serving thread (the
// transport's thread serves shard 0 and the requests on no world, shard thread i shard i),
// each on cache lines of its own, so threads do not share what they write. A scrape sums the
// slots from any thread.

#include <time.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "pong/v1/pong.pb.h"

namespace pong::server {

// A request's type as the metrics label it: its Request.kind, kUnknown for a kind this server
// does not know, kUnparsed for bytes that are no Request (or were refused unread).
enum class RequestType : uint8_t {
  kHandshake,
  kCreateWorld,
  kReset,
  kStep,
  kCloseWorld,
  kListWorlds,
  kGetGroundTruth,
  kBatch,
  kUnknown,
  kUnparsed,
};
inline constexpr int kRequestTypes = 10;
// pong.v1.ErrorCode values 0 (no error) to 10.
inline constexpr int kErrorCodes = 11;

RequestType TypeOf(const pong::v1::Request& request);
// The label value: "handshake", "create_world", ... "unknown", "unparsed".
std::string_view Name(RequestType type);
// The label value of an error code: "OK" for none, else its name without ERROR_CODE_.
std::string_view ErrorCodeLabel(int code);
// The code a reply answers with: its error's, or 0.
int ReplyCode(const pong::v1::Response& response);

// The upper bounds of the handling-time histogram's buckets, in seconds (5 us to 1 s).
const std::vector<double>& HandlingBounds();

// A histogram's state summed over the slots: cumulative counts per bound, then +Inf.
struct HandlingTimes {
  std::vector<uint64_t> cumulative;
  double sum_seconds = 0;
};

class RequestMetrics {
 public:
  // Slots for `threads` serving threads (the service's shards).
  explicit RequestMetrics(int threads);

  void Started(int slot, RequestType type) { Bump(slots_[Index(slot)].started[Of(type)]); }
  // A reply with `code` to a request of `type`; `took` from its arrival, or untimed (negative:
  // a request refused unexecuted, counted but not in the histogram).
  void Handled(int slot, RequestType type, int code, std::chrono::steady_clock::duration took);
  // Records the calling thread as the one serving `slot`, for its CPU time.
  void NoteThread(int slot);

  int threads() const { return threads_; }
  uint64_t started(RequestType type) const;
  uint64_t handled(RequestType type, int code) const;
  HandlingTimes handling(RequestType type) const;
  // CPU seconds of the thread serving `slot`; -1 before one noted itself.
  double cpu_seconds(int slot) const;

 private:
  static constexpr size_t kBuckets = 18;  // HandlingBounds() and +Inf
  struct alignas(64) Slot {
    std::array<std::atomic<uint64_t>, kRequestTypes> started{};
    std::array<std::array<std::atomic<uint64_t>, kErrorCodes>, kRequestTypes> handled{};
    std::array<std::array<std::atomic<uint64_t>, kBuckets>, kRequestTypes> buckets{};
    std::array<std::atomic<uint64_t>, kRequestTypes> nanoseconds{};
    clockid_t cpu_clock{};
    std::atomic<bool> has_clock{false};  // cpu_clock is set (released after it)
  };
  static void Bump(std::atomic<uint64_t>& counter, uint64_t n = 1) {
    counter.fetch_add(n, std::memory_order_relaxed);
  }
  static size_t Of(RequestType type) { return static_cast<size_t>(type); }
  // A slot out of range (a thread of no shard) shares slot 0.
  size_t Index(int slot) const {
    return slot >= 0 && slot < threads_ ? static_cast<size_t>(slot) : 0;
  }

  int threads_;
  std::unique_ptr<Slot[]> slots_;
  std::array<int64_t, kBuckets - 1> bounds_ns_;
};

}  // namespace pong::server
