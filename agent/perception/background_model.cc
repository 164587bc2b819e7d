#include "agent/perception/background_model.h"

#include <bit>

#include "common/check.h"

namespace bootstrap::perception {

BackgroundModel::BackgroundModel(int width, int height)
    : width_(width), height_(height), on_counts_(static_cast<size_t>(width) * height, 0) {
  P2P_CHECK(width > 0 && height > 0);
}

void BackgroundModel::Observe(p2p::BitFrameView frame) {
  P2P_CHECK(frame.width() == width_ && frame.height() == height_);
  const std::span<const uint8_t> bytes = frame.bytes();
  const size_t n = on_counts_.size();
  for (size_t i = 0; i < bytes.size(); ++i) {
    unsigned byte = bytes[i];
    while (byte != 0) {
      // Bit 7 is the first pixel of the byte (MSB-first packing).
      const int bit = std::countl_zero(static_cast<uint8_t>(byte));
      const size_t pixel = 8 * i + static_cast<size_t>(bit);
      if (pixel < n) ++on_counts_[pixel];
      byte &= ~(0x80u >> bit);
    }
  }
  ++frames_;
}

p2p::BitFrame BackgroundModel::Mode() const {
  p2p::BitFrame mode(width_, height_);
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      if (2 * static_cast<uint64_t>(on_count(x, y)) > static_cast<uint64_t>(frames_)) {
        mode.Set(x, y, true);
      }
    }
  }
  return mode;
}

}  // namespace bootstrap::perception
