#pragma once

// A reference FRAME_ENCODING_ROW_DELTA decoder for the server's tests, written pixel by pixel
// from the contract (proto/pong/v1/pong.proto) and sharing no code with the client's decoder.

#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <string>

#include "pong/common/bit_frame.h"

namespace pong::testing {

// A reference ROW_DELTA decoder, pixel by pixel from the contract (proto/pong/v1/pong.proto):
// `base` with the listed rows replaced. Beyond what a decoder must reject, it holds the encoder to
// what it promises: every listed row differs from the base's, and its runs are maximal (no empty
// gap between two runs). nullopt (with a test failure saying why) on anything else.
inline std::optional<p2p::BitFrame> ApplyRowDelta(const p2p::BitFrame& base,
                                                  const std::string& data) {
  size_t at = 0;
  bool bad = false;
  const auto fail = [&](const char* why) {
    ADD_FAILURE() << why << " at byte " << at;
    bad = true;
  };
  const auto varint = [&]() -> uint64_t {
    uint64_t value = 0;
    for (int i = 0; i < 5; ++i) {
      if (at >= data.size()) {
        fail("truncated varint");
        return 0;
      }
      const auto byte = static_cast<uint8_t>(data[at++]);
      value |= uint64_t{byte & 0x7fu} << (7 * i);
      if ((byte & 0x80) == 0) return value;
    }
    fail("varint over 5 bytes");
    return 0;
  };
  p2p::BitFrame out = base;
  const auto width = static_cast<uint64_t>(base.width());
  uint64_t next_row = 0;  // the row a skip of 0 lists
  while (!bad && at < data.size()) {
    const uint64_t y = next_row + varint();
    if (y >= static_cast<uint64_t>(base.height())) fail("row past the height");
    const uint64_t runs = varint();
    if (bad) break;
    for (uint64_t x = 0; x < width; ++x) out.Set(static_cast<int>(x), static_cast<int>(y), false);
    uint64_t x = 0;
    for (uint64_t r = 0; r < runs && !bad; ++r) {
      const uint64_t skip = varint();
      const uint64_t length = varint();
      if (r > 0 && skip == 0) fail("runs not maximal");
      if (length == 0 || x + skip + length > width) fail("run empty or past the width");
      if (bad) break;
      x += skip;
      for (uint64_t i = 0; i < length; ++i, ++x) {
        out.Set(static_cast<int>(x), static_cast<int>(y), true);
      }
    }
    bool differs = false;
    for (uint64_t i = 0; i < width; ++i) {
      const auto px = static_cast<int>(i);
      const auto py = static_cast<int>(y);
      differs = differs || out.Get(px, py) != base.Get(px, py);
    }
    if (!bad && !differs) fail("a listed row is the base's");
    next_row = y + 1;
  }
  if (bad) return std::nullopt;
  return out;
}

}  // namespace pong::testing
