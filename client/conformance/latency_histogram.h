#pragma once

// LatencyHistogram: counts of round-trip times in microseconds, to 1 us below 1,024 us and to
// 1/1,024 of the value (under 0.1%) above, up to 2^31 us (35 minutes; longer times count as
// that): quantiles of any number of samples in a fixed 176 kB, so that a soak of hours keeps
// its memory flat. Copyable; not thread-safe.

#include <cstdint>
#include <vector>

namespace pong::conformance {

class LatencyHistogram {
 public:
  // Counts one time of `us` microseconds (negative counts as 0).
  void Add(float us);
  // Counts every time `other` counted.
  void Add(const LatencyHistogram& other);

  uint64_t count() const { return count_; }
  // The largest time counted, exactly; 0 when none was.
  float max() const { return max_; }
  // The time below which a share `q` (0 to 1) of the counted times fall: the lower bound of
  // the bucket of the sample of rank floor(q x count) (the last sample at q = 1); 0 when none
  // was counted.
  float Quantile(double q) const;

 private:
  static constexpr int kSubBits = 10;            // 1,024 buckets per power of two
  static constexpr int kLinear = 1 << kSubBits;  // 0 .. 1,023 us: one bucket per us
  static constexpr int kMaxBits = 31;            // times up to 2^31 us
  static constexpr int kBuckets = kLinear + (kMaxBits - kSubBits) * kLinear;

  static int Bucket(uint64_t us);
  static float LowerBound(int bucket);

  std::vector<uint64_t> counts_ = std::vector<uint64_t>(kBuckets);
  uint64_t count_ = 0;
  float max_ = 0;
};

}  // namespace pong::conformance
