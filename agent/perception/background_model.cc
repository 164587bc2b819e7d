#include "agent/perception/background_model.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "pong/common/check.h"

namespace bootstrap::perception {
namespace {

// A frame's 8 bytes as they lie in memory, as one number whose bit 63 is the first pixel (the
// frame packs its pixels MSB first).
uint64_t PixelOrder(uint64_t memory_word) {
  if constexpr (std::endian::native == std::endian::little) {
    return __builtin_bswap64(memory_word);
  } else {
    return memory_word;
  }
}

}  // namespace

BackgroundModel::BackgroundModel(int width, int height, int max_off_run)
    : width_(width),
      height_(height),
      max_off_run_(static_cast<uint32_t>(max_off_run)),
      previous_((static_cast<size_t>(width) * height + 63) / 64, 0),
      changed_words_(previous_.size()),
      pixels_(static_cast<size_t>(width) * height) {
  P2P_CHECK(width > 0 && height > 0 && max_off_run >= 0);
}

void BackgroundModel::Update(size_t w, uint64_t now) {
  const uint64_t before = previous_[w];
  previous_[w] = now;
  const uint64_t on = PixelOrder(now);
  uint64_t changed = PixelOrder(now ^ before);
  const auto frame = static_cast<uint32_t>(frames_);
  const size_t first = 64 * w;
  // A pixel turned on ends a run of off-frames (the longest kept); one turned off ends a run
  // of on-frames (its votes counted). Either way its new run begins with this frame.
  while (changed != 0) {
    const int bit = std::countl_zero(changed);
    PixelRuns& p = pixels_[first + static_cast<size_t>(bit)];
    const uint64_t mask = uint64_t{1} << (63 - bit);
    const uint32_t run = frame - p.run_start;
    // No branch on the pixel's new value (noise makes it unpredictable): an off run ending
    // with 0 added to the on-frames, an on run ending with 0 as the longest off run.
    const uint32_t turned_on = (on & mask) != 0 ? ~uint32_t{0} : 0;
    p.longest_off = std::max(p.longest_off, run & turned_on);
    p.ended_on += run & ~turned_on;
    p.run_start = frame;
    changed &= ~mask;
  }
}

void BackgroundModel::Observe(p2p::BitFrameView frame) {
  P2P_CHECK(frame.width() == width_ && frame.height() == height_);
  const std::span<const uint8_t> bytes = frame.bytes();
  const size_t n = pixels_.size();
  const size_t full_words = n / 64;
  auto load = [&](size_t w) {
    uint64_t word;
    std::memcpy(&word, bytes.data() + 8 * w, sizeof(word));
    return word;
  };
  // The words that differ from the previous frame's, listed first with no branch per word
  // (noise makes a word's test unpredictable), in blocks of 8 words of which those that equal
  // the previous frame's (most of a frame: the walls, the empty field, a resting paddle) cost
  // one test.
  constexpr size_t kBlock = 8;
  uint32_t* changed = changed_words_.data();
  size_t count = 0;
  auto list = [&](size_t word) {
    changed[count] = static_cast<uint32_t>(word);
    count += load(word) != previous_[word] ? 1 : 0;
  };
  size_t w = 0;
  for (; w + kBlock <= full_words; w += kBlock) {
    uint64_t differ = 0;
    for (size_t k = 0; k < kBlock; ++k) differ |= load(w + k) ^ previous_[w + k];
    if (differ == 0) continue;
    for (size_t k = 0; k < kBlock; ++k) list(w + k);
  }
  for (; w < full_words; ++w) list(w);
  for (size_t c = 0; c < count; ++c) Update(changed[c], load(changed[c]));
  if (full_words < previous_.size()) {
    // The last pixels, in a word padded with 0 (the frame's padding bits are not pixels).
    uint64_t tail = 0;
    std::memcpy(&tail, bytes.data() + 8 * full_words, bytes.size() - 8 * full_words);
    const uint64_t pixels = ~uint64_t{0} << (64 - n % 64);
    const uint64_t now = PixelOrder(PixelOrder(tail) & pixels);
    if (now != previous_[full_words]) Update(full_words, now);
  }
  ++frames_;
}

bool BackgroundModel::on_now(size_t i) const {
  return (PixelOrder(previous_[i / 64]) >> (63 - i % 64) & 1) != 0;
}

uint32_t BackgroundModel::on_count(int x, int y) const {
  const size_t i = static_cast<size_t>(y) * width_ + x;
  const PixelRuns& p = pixels_[i];
  // The current run of on-frames, if any, has not ended yet.
  return p.ended_on + (on_now(i) ? static_cast<uint32_t>(frames_) - p.run_start : 0);
}

uint32_t BackgroundModel::longest_off_run(int x, int y) const {
  const size_t i = static_cast<size_t>(y) * width_ + x;
  const PixelRuns& p = pixels_[i];
  if (on_now(i)) return p.longest_off;
  return std::max(p.longest_off, static_cast<uint32_t>(frames_) - p.run_start);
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
