#include "agent/learning/tile_coder.h"

#include <cmath>
#include <utility>

#include "pong/common/check.h"

namespace bootstrap::learning {
namespace {

// Python's // on integers: rounds towards negative infinity (C++ / truncates towards 0).
int64_t FloorDiv(int64_t a, int64_t b) {
  int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

}  // namespace

p2p::Status TileCoderConfig::Validate() const {
  if (num_tilings < 1) return p2p::InvalidArgument("tile coder num_tilings must be >= 1");
  if (tile_widths.empty() ||
      tile_widths.size() > static_cast<size_t>(IndexHashTable::kMaxCoords - 1)) {
    return p2p::InvalidArgument("tile coder needs 1 to 7 inputs (tile_widths)");
  }
  for (double w : tile_widths) {
    if (!(w > 0) || !std::isfinite(w)) {
      return p2p::InvalidArgument("tile coder tile widths must be finite and > 0");
    }
  }
  if (memory_size < num_tilings) {
    return p2p::InvalidArgument("tile coder memory_size must be >= num_tilings");
  }
  return p2p::Status::Ok();
}

TileCoder::TileCoder(TileCoderConfig config)
    : config_(std::move(config)),
      table_(config_.memory_size),
      quantized_(config_.tile_widths.size()),
      coords_(config_.tile_widths.size() + 1) {
  P2P_CHECK(config_.Validate().ok());
}

void TileCoder::Tiles(std::span<const double> inputs, ActiveFeatures& out) {
  P2P_CHECK(inputs.size() == config_.tile_widths.size());
  const int64_t n = config_.num_tilings;
  for (size_t k = 0; k < inputs.size(); ++k) {
    P2P_CHECK(std::isfinite(inputs[k]));
    quantized_[k] = static_cast<int64_t>(
        std::floor(inputs[k] / config_.tile_widths[k] * static_cast<double>(n)));
  }
  out.Clear();
  for (int64_t t = 0; t < n; ++t) {
    coords_[0] = t;
    int64_t b = t;
    for (size_t k = 0; k < quantized_.size(); ++k) {
      coords_[k + 1] = FloorDiv(quantized_[k] + b, n);
      b += 2 * t;
    }
    out.Add(table_.GetIndex(coords_));
  }
}

}  // namespace bootstrap::learning
