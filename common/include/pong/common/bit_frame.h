#pragma once

// BitFrame: a binary image stored one bit per pixel, the project's single frame type, and
// BitFrameView, a read-only view of one.
//
// Layout (the same as on the wire, see proto/pong/v1/pong.proto): pixels in row-major order,
// pixel (x, y) has index i = y * width + x, stored in byte i / 8 at bit 7 - i % 8 (most
// significant bit first, numpy.packbits' default order). The last byte is zero-padded.
// A 300 x 200 frame is 7,500 bytes.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pong/common/check.h"

namespace p2p {

// Bytes of a packed frame of width x height pixels.
constexpr size_t PackedSize(int width, int height) {
  return (static_cast<size_t>(width) * static_cast<size_t>(height) + 7) / 8;
}

// Sets the bits [begin, end) (begin < end, bit indices as pixel indices above) of a packed
// frame: whole bytes at once between the first and the last.
inline void SetPackedBits(uint8_t* packed, uint64_t begin, uint64_t end) {
  const uint64_t first = begin >> 3;
  const uint64_t last = (end - 1) >> 3;
  const auto head = static_cast<uint8_t>(0xffu >> (begin & 7));
  const auto tail = static_cast<uint8_t>(0xffu << (7 - ((end - 1) & 7)));
  if (first == last) {
    packed[first] |= static_cast<uint8_t>(head & tail);
    return;
  }
  packed[first] |= head;
  std::fill(packed + first + 1, packed + last, uint8_t{0xff});
  packed[last] |= tail;
}

// Clears the bits [begin, end) (begin < end) of a packed frame, the inverse of SetPackedBits.
inline void ClearPackedBits(uint8_t* packed, uint64_t begin, uint64_t end) {
  const uint64_t first = begin >> 3;
  const uint64_t last = (end - 1) >> 3;
  const auto head = static_cast<uint8_t>(0xffu >> (begin & 7));
  const auto tail = static_cast<uint8_t>(0xffu << (7 - ((end - 1) & 7)));
  if (first == last) {
    packed[first] &= static_cast<uint8_t>(~(head & tail));
    return;
  }
  packed[first] &= static_cast<uint8_t>(~head);
  std::fill(packed + first + 1, packed + last, uint8_t{0});
  packed[last] &= static_cast<uint8_t>(~tail);
}

// BitFrameView: a read-only, non-owning view of a packed frame (BitFrame's layout), for code
// that only reads frames (perception): a frame decoded by the client or rendered by a world is
// read where it lies, without a copy. The viewed bytes must outlive the view.
class BitFrameView {
 public:
  BitFrameView() = default;
  // `packed` holds PackedSize(width, height) bytes (CHECKed).
  BitFrameView(int width, int height, std::span<const uint8_t> packed)
      : width_(width), height_(height), bytes_(packed) {
    P2P_CHECK(width >= 0 && height >= 0 && packed.size() == PackedSize(width, height));
  }

  int width() const { return width_; }
  int height() const { return height_; }
  size_t pixel_count() const { return static_cast<size_t>(width_) * height_; }
  std::span<const uint8_t> bytes() const { return bytes_; }

  // Pixel (x, y); 0 <= x < width, 0 <= y < height.
  bool Get(int x, int y) const {
    P2P_CHECK(x >= 0 && x < width_ && y >= 0 && y < height_);
    const size_t i = static_cast<size_t>(y) * width_ + x;
    return (bytes_[i >> 3] >> (7 - (i & 7))) & 1;
  }

 private:
  int width_ = 0;
  int height_ = 0;
  std::span<const uint8_t> bytes_;
};

class BitFrame {
 public:
  BitFrame() = default;
  // An all-off frame of width x height pixels (both > 0).
  BitFrame(int width, int height)
      : width_(width), height_(height), bytes_(PackedSize(width, height), 0) {
    P2P_CHECK(width > 0 && height > 0);
  }
  // A copy of `frame`, e.g. to keep or compare a frame viewed where a client decoded it.
  explicit BitFrame(BitFrameView frame) { Assign(frame); }

  int width() const { return width_; }
  int height() const { return height_; }
  size_t pixel_count() const { return static_cast<size_t>(width_) * height_; }

  // Pixel (x, y); 0 <= x < width, 0 <= y < height.
  bool Get(int x, int y) const {
    const size_t i = Index(x, y);
    return (bytes_[i >> 3] >> (7 - (i & 7))) & 1;
  }
  void Set(int x, int y, bool on) {
    const size_t i = Index(x, y);
    const auto mask = static_cast<uint8_t>(0x80u >> (i & 7));
    if (on) {
      bytes_[i >> 3] |= mask;
    } else {
      bytes_[i >> 3] &= static_cast<uint8_t>(~mask);
    }
  }
  void Flip(size_t index) { bytes_[index >> 3] ^= static_cast<uint8_t>(0x80u >> (index & 7)); }

  // Sets the pixels of row y from column x0 to x1 inclusive (clipped to the frame).
  void SetRowSpan(int y, int x0, int x1) {
    if (y < 0 || y >= height_) return;
    x0 = x0 < 0 ? 0 : x0;
    x1 = x1 >= width_ ? width_ - 1 : x1;
    for (int x = x0; x <= x1; ++x) Set(x, y, true);
  }

  void Clear() { std::fill(bytes_.begin(), bytes_.end(), uint8_t{0}); }

  // Number of on-pixels.
  size_t CountOn() const {
    size_t n = 0;
    for (uint8_t b : bytes_) n += static_cast<size_t>(__builtin_popcount(b));
    return n;
  }

  std::span<const uint8_t> bytes() const { return bytes_; }
  std::span<uint8_t> mutable_bytes() { return bytes_; }
  BitFrameView view() const { return BitFrameView(width_, height_, bytes_); }
  operator BitFrameView() const { return view(); }  // NOLINT: a frame is readable as a view

  // Replaces the contents with a copy of `frame`. Reuses the existing allocation when the
  // size matches.
  void Assign(BitFrameView frame) { Assign(frame.width(), frame.height(), frame.bytes()); }

  // Replaces the contents with `packed` (PackedSize(width, height) bytes, checked by callers
  // that take untrusted input). Reuses the existing allocation when the size matches.
  void Assign(int width, int height, std::span<const uint8_t> packed) {
    P2P_CHECK(packed.size() == PackedSize(width, height));
    width_ = width;
    height_ = height;
    bytes_.assign(packed.begin(), packed.end());
  }

  friend bool operator==(const BitFrame&, const BitFrame&) = default;

 private:
  size_t Index(int x, int y) const {
    P2P_CHECK(x >= 0 && x < width_ && y >= 0 && y < height_);
    return static_cast<size_t>(y) * width_ + x;
  }

  int width_ = 0;
  int height_ = 0;
  std::vector<uint8_t> bytes_;
};

}  // namespace p2p
