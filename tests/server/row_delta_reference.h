#pragma once

// A reference FRAME_ENCODING_ROW_DELTA decoder for the server's tests and the fuzzers, written
// pixel by pixel from the contract (proto/pong/v1/pong.proto) and sharing no code with the
// client's decoder.

#include <fmt/format.h>

#include <cstdint>
#include <string>

#include "pong/common/bit_frame.h"
#include "pong/common/status.h"

namespace pong::testing {

// What ApplyRowDelta holds the data to: what any decoder must reject (kDecoder), or that and
// what the server's encoder promises besides (kEncoder).
enum class RowDeltaRules { kDecoder, kEncoder };

// `base` with the rows ROW_DELTA `data` lists replaced. A decoder must reject truncation, a
// varint over 5 bytes, an empty run or one past the width and a row past the height; with
// kEncoder every listed row must also differ from the base's and its runs be maximal (no empty
// gap between two runs). An error names what was wrong and where.
inline p2p::Result<p2p::BitFrame> ApplyRowDelta(const p2p::BitFrame& base, const std::string& data,
                                                RowDeltaRules rules = RowDeltaRules::kEncoder) {
  const bool encoder = rules == RowDeltaRules::kEncoder;
  size_t at = 0;
  std::string error;
  const auto fail = [&](const char* why) {
    if (error.empty()) error = fmt::format("{} at byte {}", why, at);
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
  while (error.empty() && at < data.size()) {
    const uint64_t y = next_row + varint();
    if (y >= static_cast<uint64_t>(base.height())) fail("row past the height");
    const uint64_t runs = varint();
    if (!error.empty()) break;
    const auto row = static_cast<int>(y);
    for (uint64_t x = 0; x < width; ++x) out.Set(static_cast<int>(x), row, false);
    uint64_t x = 0;
    for (uint64_t r = 0; r < runs && error.empty(); ++r) {
      const uint64_t skip = varint();
      const uint64_t length = varint();
      if (encoder && r > 0 && skip == 0) fail("runs not maximal");
      if (length == 0 || x + skip + length > width) fail("run empty or past the width");
      if (!error.empty()) break;
      x += skip;
      for (uint64_t i = 0; i < length; ++i, ++x) out.Set(static_cast<int>(x), row, true);
    }
    bool differs = !encoder;
    for (uint64_t i = 0; i < width; ++i) {
      differs = differs || out.Get(static_cast<int>(i), row) != base.Get(static_cast<int>(i), row);
    }
    if (!differs) fail("a listed row is the base's");
    next_row = y + 1;
  }
  if (!error.empty()) return p2p::InvalidArgument("ROW_DELTA data: " + error);
  return out;
}

}  // namespace pong::testing
