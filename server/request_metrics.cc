#include "server/request_metrics.h"

#include <pthread.h>

#include <algorithm>
#include <cmath>

#include "pong/common/check.h"

namespace pong::server {

RequestType TypeOf(const pong::v1::Request& request) {
  switch (request.kind_case()) {
    case pong::v1::Request::kHandshake:
      return RequestType::kHandshake;
    case pong::v1::Request::kCreateWorld:
      return RequestType::kCreateWorld;
    case pong::v1::Request::kReset:
      return RequestType::kReset;
    case pong::v1::Request::kStep:
      return RequestType::kStep;
    case pong::v1::Request::kCloseWorld:
      return RequestType::kCloseWorld;
    case pong::v1::Request::kListWorlds:
      return RequestType::kListWorlds;
    case pong::v1::Request::kGetGroundTruth:
      return RequestType::kGetGroundTruth;
    case pong::v1::Request::kBatch:
      return RequestType::kBatch;
    case pong::v1::Request::KIND_NOT_SET:
      break;
  }
  return RequestType::kUnknown;
}

std::string_view Name(RequestType type) {
  static constexpr std::array<std::string_view, kRequestTypes> kNames = {
      "handshake",   "create_world",     "reset", "step",    "close_world",
      "list_worlds", "get_ground_truth", "batch", "unknown", "unparsed"};
  return kNames[static_cast<size_t>(type)];
}

std::string_view ErrorCodeLabel(int code) {
  static constexpr std::array<std::string_view, kErrorCodes> kNames = {"OK",
                                                                       "MALFORMED",
                                                                       "UNKNOWN_REQUEST",
                                                                       "VERSION_MISMATCH",
                                                                       "INVALID_ARGUMENT",
                                                                       "NOT_FOUND",
                                                                       "FAILED_PRECONDITION",
                                                                       "TOO_LARGE",
                                                                       "RESOURCE_EXHAUSTED",
                                                                       "PERMISSION_DENIED",
                                                                       "INTERNAL"};
  return code >= 0 && code < kErrorCodes ? kNames[static_cast<size_t>(code)] : "INTERNAL";
}

int ReplyCode(const pong::v1::Response& response) {
  if (!response.has_error()) return 0;
  const int code = static_cast<int>(response.error().code());
  return code >= 0 && code < kErrorCodes ? code : pong::v1::ERROR_CODE_INTERNAL;
}

const std::vector<double>& HandlingBounds() {
  static const std::vector<double> kBounds = {5e-6, 1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4,
                                              5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2,
                                              5e-2, 0.1,  0.25,   0.5,  1};
  return kBounds;
}

RequestMetrics::RequestMetrics(int threads)
    : threads_(std::max(threads, 1)),
      slots_(std::make_unique<Slot[]>(static_cast<size_t>(threads_))) {
  const auto& bounds = HandlingBounds();
  P2P_CHECK(bounds.size() == bounds_ns_.size());
  for (size_t i = 0; i < bounds_ns_.size(); ++i) {
    bounds_ns_[i] = std::llround(bounds[i] * 1e9);
  }
}

void RequestMetrics::Handled(int slot, RequestType type, int code,
                             std::chrono::steady_clock::duration took) {
  Slot& s = slots_[Index(slot)];
  const size_t t = Of(type);
  Bump(s.handled[t][static_cast<size_t>(std::clamp(code, 0, kErrorCodes - 1))]);
  if (took.count() < 0) return;
  const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(took).count();
  const size_t bucket = static_cast<size_t>(
      std::lower_bound(bounds_ns_.begin(), bounds_ns_.end(), ns) - bounds_ns_.begin());
  Bump(s.buckets[t][bucket]);
  Bump(s.nanoseconds[t], static_cast<uint64_t>(ns));
}

void RequestMetrics::NoteThread(int slot) {
  Slot& s = slots_[Index(slot)];
  clockid_t clock;
  if (pthread_getcpuclockid(pthread_self(), &clock) != 0) return;
  s.cpu_clock = clock;
  s.has_clock.store(true, std::memory_order_release);
}

uint64_t RequestMetrics::started(RequestType type) const {
  uint64_t total = 0;
  for (int i = 0; i < threads_; ++i) {
    total += slots_[static_cast<size_t>(i)].started[Of(type)].load(std::memory_order_relaxed);
  }
  return total;
}

uint64_t RequestMetrics::handled(RequestType type, int code) const {
  uint64_t total = 0;
  for (int i = 0; i < threads_; ++i) {
    total += slots_[static_cast<size_t>(i)].handled[Of(type)][static_cast<size_t>(code)].load(
        std::memory_order_relaxed);
  }
  return total;
}

HandlingTimes RequestMetrics::handling(RequestType type) const {
  HandlingTimes times;
  times.cumulative.assign(kBuckets, 0);
  uint64_t nanoseconds = 0;
  for (int i = 0; i < threads_; ++i) {
    const Slot& s = slots_[static_cast<size_t>(i)];
    for (size_t b = 0; b < kBuckets; ++b) {
      times.cumulative[b] += s.buckets[Of(type)][b].load(std::memory_order_relaxed);
    }
    nanoseconds += s.nanoseconds[Of(type)].load(std::memory_order_relaxed);
  }
  for (size_t b = 1; b < kBuckets; ++b) times.cumulative[b] += times.cumulative[b - 1];
  times.sum_seconds = static_cast<double>(nanoseconds) * 1e-9;
  return times;
}

double RequestMetrics::cpu_seconds(int slot) const {
  const Slot& s = slots_[Index(slot)];
  if (!s.has_clock.load(std::memory_order_acquire)) return -1;
  timespec ts{};
  if (clock_gettime(s.cpu_clock, &ts) != 0) return -1;
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

}  // namespace pong::server
