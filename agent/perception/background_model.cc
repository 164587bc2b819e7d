#include "agent/perception/background_model.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "pong/common/check.h"

namespace bootstrap::perception {

BackgroundModel::BackgroundModel(int width, int height, int max_off_run)
    : width_(width),
      height_(height),
      max_off_run_(static_cast<uint32_t>(max_off_run)),
      on_counts_(static_cast<size_t>(width) * height, 0),
      last_on_end_(on_counts_.size(), 0),
      longest_off_(on_counts_.size(), 0) {
  P2P_CHECK(width > 0 && height > 0 && max_off_run >= 0);
}

void BackgroundModel::Observe(p2p::BitFrameView frame) {
  P2P_CHECK(frame.width() == width_ && frame.height() == height_);
  const std::span<const uint8_t> bytes = frame.bytes();
  const size_t n = on_counts_.size();
  uint32_t* counts = on_counts_.data();
  uint32_t* last_end = last_on_end_.data();
  uint32_t* longest = longest_off_.data();
  const auto now = static_cast<uint32_t>(frames_);
  // Pixel i is on in this frame: count it and close the run of off frames before.
  auto on = [&](size_t i) {
    ++counts[i];
    longest[i] = std::max(longest[i], now - last_end[i]);
    last_end[i] = now + 1;
  };
  // 64 pixels at a time: off words (most of a frame) cost one test, all-on words (the walls)
  // one loop the compiler vectorizes, and the others one step per on pixel. The last word may
  // hold padding bits past pixel n - 1, which are not pixels.
  const size_t full_words = n / 64;
  for (size_t w = 0; w < full_words; ++w) {
    uint64_t word;
    std::memcpy(&word, bytes.data() + 8 * w, sizeof(word));
    if (word == 0) continue;
    const size_t first = 64 * w;
    if (word == ~uint64_t{0}) {
      for (size_t i = first; i < first + 64; ++i) on(i);
      continue;
    }
    if constexpr (std::endian::native == std::endian::little) word = __builtin_bswap64(word);
    // Bit 63 is the first pixel of the word (MSB-first packing).
    while (word != 0) {
      const int bit = std::countl_zero(word);
      on(first + static_cast<size_t>(bit));
      word &= ~(uint64_t{1} << (63 - bit));
    }
  }
  for (size_t i = 8 * full_words; i < bytes.size(); ++i) {
    unsigned byte = bytes[i];
    while (byte != 0) {
      const int bit = std::countl_zero(static_cast<uint8_t>(byte));
      const size_t pixel = 8 * i + static_cast<size_t>(bit);
      if (pixel < n) on(pixel);
      byte &= ~(0x80u >> bit);
    }
  }
  ++frames_;
}

uint32_t BackgroundModel::longest_off_run(int x, int y) const {
  const size_t i = static_cast<size_t>(y) * width_ + x;
  return std::max(longest_off_[i], static_cast<uint32_t>(frames_) - last_on_end_[i]);
}

p2p::BitFrame BackgroundModel::Mode() const {
  p2p::BitFrame mode(width_, height_);
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      if (2 * static_cast<uint64_t>(on_count(x, y)) > static_cast<uint64_t>(frames_) &&
          longest_off_run(x, y) <= max_off_run_) {
        mode.Set(x, y, true);
      }
    }
  }
  return mode;
}

}  // namespace bootstrap::perception
