#include "client/conformance/latency_histogram.h"

#include <algorithm>
#include <bit>

namespace pong::conformance {

int LatencyHistogram::Bucket(uint64_t us) {
  us = std::min<uint64_t>(us, (uint64_t{1} << kMaxBits) - 1);
  if (us < kLinear) return static_cast<int>(us);
  // Above the linear range: the power of two, then the top kSubBits bits below its leading one.
  const int shift = static_cast<int>(std::bit_width(us)) - 1 - kSubBits;
  return kLinear + shift * kLinear + static_cast<int>((us >> shift) - kLinear);
}

float LatencyHistogram::LowerBound(int bucket) {
  if (bucket < kLinear) return static_cast<float>(bucket);
  const int shift = (bucket - kLinear) / kLinear;
  const int mantissa = (bucket - kLinear) % kLinear + kLinear;
  return static_cast<float>(static_cast<uint64_t>(mantissa) << shift);
}

void LatencyHistogram::Add(float us) {
  us = std::max(us, 0.0f);
  ++counts_[static_cast<size_t>(Bucket(static_cast<uint64_t>(us)))];
  ++count_;
  max_ = std::max(max_, us);
}

void LatencyHistogram::Add(const LatencyHistogram& other) {
  for (size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
  count_ += other.count_;
  max_ = std::max(max_, other.max_);
}

float LatencyHistogram::Quantile(double q) const {
  if (count_ == 0) return 0;
  const uint64_t rank =
      std::min(count_ - 1, static_cast<uint64_t>(std::clamp(q, 0.0, 1.0) * count_));
  uint64_t below = 0;
  for (size_t i = 0; i < counts_.size(); ++i) {
    below += counts_[i];
    if (below > rank) return LowerBound(static_cast<int>(i));
  }
  return max_;
}

}  // namespace pong::conformance
