#include "client/python/native/row_runs_decoder.h"

#include <algorithm>
#include <cstring>

#include "pong/common/bit_frame.h"

namespace {

// Values above this read as it, as in the numpy parser: no valid frame holds one, and every
// sum of a row's values then stays far inside int64.
constexpr uint64_t kValueCap = uint64_t{1} << 29;

// Reads the varint at `at`, known to end within 5 bytes (PongRowRunsCheck's first pass).
inline uint64_t Read(const uint8_t*& at) {
  uint64_t value = *at & 0x7fu;
  for (int shift = 7; *at++ & 0x80u; shift += 7) value |= uint64_t{*at & 0x7fu} << shift;
  return std::min(value, kValueCap);
}

int32_t Fail(PongRowRunsError* error, int32_t fault, int64_t row = 0, int64_t run = 0,
             int64_t x = 0) {
  error->fault = fault;
  error->row = row;
  error->run = run;
  error->x = x;
  return fault;
}

// Checks one frame of `size` bytes; its run count into `runs`.
int32_t CheckFrame(const uint8_t* data, int64_t size, int32_t width, int32_t height, int64_t& runs,
                   PongRowRunsError* error) {
  if (size < height) return Fail(error, kPongRowRunsTooShort);
  if (data[size - 1] & 0x80u) return Fail(error, kPongRowRunsVarintTruncated);
  // The varints: `values` of them, none longer than 5 bytes.
  int64_t values = 0;
  int continued = 0;
  for (int64_t i = 0; i < size; ++i) {
    if (data[i] & 0x80u) {
      if (++continued == 5) return Fail(error, kPongRowRunsVarintTooLong);
    } else {
      continued = 0;
      ++values;
    }
  }
  // The rows, as the numpy parser orders its faults: where the rows end first, then the first
  // zero length, then the first run past the width.
  const uint8_t* at = data;
  int64_t value = 0;  // the index of the next varint
  int64_t zero_row = -1;
  int64_t zero_run = 0;
  int64_t wide_row = -1;
  int64_t wide_run = 0;
  int64_t wide_x = 0;
  runs = 0;
  for (int32_t y = 0; y < height; ++y) {
    if (value >= values) return Fail(error, kPongRowRunsEndsInsideRow, y);
    const auto count = static_cast<int64_t>(Read(at));
    if (value + 1 + 2 * count > values) return Fail(error, kPongRowRunsEndsInsideRow, y);
    value += 1 + 2 * count;
    runs += count;
    int64_t x = 0;
    for (int64_t r = 0; r < count; ++r) {
      x += static_cast<int64_t>(Read(at));
      const auto length = static_cast<int64_t>(Read(at));
      x += length;
      if (length == 0 && zero_row < 0) {
        zero_row = y;
        zero_run = r;
      }
      if (x > width && wide_row < 0) {
        wide_row = y;
        wide_run = r;
        wide_x = x;
      }
    }
  }
  if (value != values) return Fail(error, kPongRowRunsTrailingBytes);
  if (zero_row >= 0) return Fail(error, kPongRowRunsZeroLength, zero_row, zero_run);
  if (wide_row >= 0) return Fail(error, kPongRowRunsPastWidth, wide_row, wide_run, wide_x);
  return kPongRowRunsOk;
}

// Calls on_run(y, x, length) for each run of checked frame data at `at`, advancing `at`.
template <typename OnRun>
void ForEachRun(const uint8_t*& at, int32_t height, OnRun on_run) {
  for (int32_t y = 0; y < height; ++y) {
    const uint64_t count = Read(at);
    uint64_t x = 0;
    for (uint64_t r = 0; r < count; ++r) {
      x += Read(at);
      const uint64_t length = Read(at);
      on_run(y, x, length);
      x += length;
    }
  }
}

// Calls on_run(begin, end) for each maximal run [begin, end) of lit pixels of a packed frame
// of `pixels` pixels, rows `width` long, in order. The bits are read 64 at a time, the first
// pixel the most significant bit, the padding bits as dark; dark words are skipped whole, the
// run boundaries in a word found by counting leading zeros, and a lit stretch cut at the starts
// of the rows it spans.
template <typename OnRun>
void ForEachLitRun(const uint8_t* packed, uint64_t width, uint64_t pixels, OnRun on_run) {
  const uint64_t size = (pixels + 7) / 8;
  bool open = false;
  uint64_t begin = 0;  // the open stretch's first pixel
  const auto close = [&](uint64_t end) {
    for (uint64_t row = (begin / width + 1) * width; row < end; row += width) {
      on_run(begin, row);
      begin = row;
    }
    on_run(begin, end);
    open = false;
  };
  for (uint64_t b = 0; b < size; b += 8) {
    if (!open) {  // a dark stretch: 32 bytes at a time
      for (uint64_t w[4]; b + 32 <= size; b += 32) {
        std::memcpy(w, packed + b, sizeof w);
        if ((w[0] | w[1] | w[2] | w[3]) != 0) break;
      }
      if (b >= size) break;
    }
    const uint64_t first = b * 8;  // the word's first pixel (< pixels)
    uint64_t word = 0;
    if (b + 8 <= size) {
      std::memcpy(&word, packed + b, sizeof word);
      word = __builtin_bswap64(word);  // the first byte most significant
    } else {
      for (uint64_t i = 0; b + i < size; ++i) word |= uint64_t{packed[b + i]} << (56 - 8 * i);
    }
    if (pixels - first < 64) word &= ~uint64_t{0} << (64 - (pixels - first));
    if (word == 0 && !open) continue;
    for (uint64_t at = 0; at < 64;) {  // the word's bits from `at` on are still to read
      const uint64_t rest = word << at;
      if (open) {
        const uint64_t dark = ~rest;  // its leading ones are the stretch's continuation
        at += dark == 0 ? 64 - at : std::min<uint64_t>(__builtin_clzll(dark), 64 - at);
        if (at < 64) close(first + at);
      } else {
        if (rest == 0) break;
        at += __builtin_clzll(rest);
        begin = first + at;
        open = true;
      }
    }
  }
  if (open) close(pixels);
}

// The 8 pixels (bytes of 0/1, in memory order) of each packed byte, most significant bit first.
struct PixelTable {
  uint64_t pixels[256];
  constexpr PixelTable() : pixels() {
    for (unsigned byte = 0; byte < 256; ++byte) {
      uint8_t bytes[8] = {};
      for (unsigned i = 0; i < 8; ++i) bytes[i] = (byte >> (7 - i)) & 1u;
      uint64_t word = 0;
      for (int i = 7; i >= 0; --i) word = word << 8 | bytes[i];  // bytes[0] first in memory
      pixels[byte] = word;
    }
  }
};

// Little-endian: word's low byte is its first in memory (the table above assumes it).
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "PixelTable assumes little-endian");
constexpr PixelTable kPixelTable;

}  // namespace

extern "C" {

__attribute__((visibility("default"))) int32_t PongRowRunsCheck(const uint8_t* data,
                                                                const int64_t* sizes, int64_t count,
                                                                int32_t width, int32_t height,
                                                                int64_t* offsets,
                                                                PongRowRunsError* error) {
  offsets[0] = 0;
  for (int64_t f = 0; f < count; ++f) {
    int64_t runs = 0;
    if (const int32_t fault = CheckFrame(data, sizes[f], width, height, runs, error)) {
      error->frame = f;
      error->size = sizes[f];
      return fault;
    }
    offsets[f + 1] = offsets[f] + runs;
    data += sizes[f];
  }
  return kPongRowRunsOk;
}

__attribute__((visibility("default"))) void PongRowRunsRuns(const uint8_t* data, int64_t count,
                                                            int32_t height, int64_t* y, int64_t* x,
                                                            int64_t* length) {
  // Checked frames end exactly where the next begins, so the data reads straight through.
  for (int64_t f = 0; f < count; ++f) {
    ForEachRun(data, height, [&](int32_t row, uint64_t begin, uint64_t run_length) {
      *y++ = row;
      *x++ = static_cast<int64_t>(begin);
      *length++ = static_cast<int64_t>(run_length);
    });
  }
}

__attribute__((visibility("default"))) void PongRowRunsPixels(const uint8_t* data, int64_t count,
                                                              int32_t width, int32_t height,
                                                              uint8_t* pixels) {
  const auto frame_size = static_cast<size_t>(width) * static_cast<size_t>(height);
  std::memset(pixels, 0, frame_size * static_cast<size_t>(count));
  for (int64_t f = 0; f < count; ++f, pixels += frame_size) {
    ForEachRun(data, height, [&](int32_t row, uint64_t begin, uint64_t run_length) {
      std::memset(pixels + static_cast<size_t>(row) * static_cast<size_t>(width) + begin, 1,
                  run_length);
    });
  }
}

__attribute__((visibility("default"))) void PongRowRunsPacked(const uint8_t* data, int64_t count,
                                                              int32_t width, int32_t height,
                                                              uint8_t* packed) {
  const size_t frame_size = p2p::PackedSize(width, height);
  std::memset(packed, 0, frame_size * static_cast<size_t>(count));
  for (int64_t f = 0; f < count; ++f, packed += frame_size) {
    ForEachRun(data, height, [&](int32_t row, uint64_t begin, uint64_t run_length) {
      const uint64_t first = static_cast<uint64_t>(row) * static_cast<uint64_t>(width) + begin;
      p2p::SetPackedBits(packed, first, first + run_length);
    });
  }
}

__attribute__((visibility("default"))) void PongPackedPixels(const uint8_t* packed, int64_t count,
                                                             int32_t width, int32_t height,
                                                             uint8_t* pixels) {
  const auto frame_pixels = static_cast<size_t>(width) * static_cast<size_t>(height);
  const size_t frame_size = p2p::PackedSize(width, height);
  const size_t whole = frame_pixels / 8;  // bytes of 8 pixels, without padding
  for (int64_t f = 0; f < count; ++f, packed += frame_size, pixels += frame_pixels) {
    // Most of a frame is dark: 8 zero bytes at once are 64 dark pixels.
    size_t b = 0;
    for (; b + 8 <= whole; b += 8) {
      uint64_t word = 0;
      std::memcpy(&word, packed + b, sizeof word);
      if (word == 0) {
        std::memset(pixels + 8 * b, 0, 64);
        continue;
      }
      for (size_t i = b; i < b + 8; ++i) {
        std::memcpy(pixels + 8 * i, &kPixelTable.pixels[packed[i]], 8);
      }
    }
    for (; b < whole; ++b) std::memcpy(pixels + 8 * b, &kPixelTable.pixels[packed[b]], 8);
    for (size_t p = 8 * whole; p < frame_pixels; ++p) {
      pixels[p] = (packed[p / 8] >> (7 - p % 8)) & 1u;
    }
  }
}

__attribute__((visibility("default"))) void PongPackedRunsCount(const uint8_t* packed,
                                                                int64_t count, int32_t width,
                                                                int32_t height, int64_t* offsets) {
  const auto pixels = static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
  const uint64_t frame_size = p2p::PackedSize(width, height);
  offsets[0] = 0;
  for (int64_t f = 0; f < count; ++f, packed += frame_size) {
    int64_t runs = 0;
    ForEachLitRun(packed, static_cast<uint64_t>(width), pixels,
                  [&](uint64_t, uint64_t) { ++runs; });
    offsets[f + 1] = offsets[f] + runs;
  }
}

__attribute__((visibility("default"))) void PongPackedRuns(const uint8_t* packed, int64_t count,
                                                           int32_t width, int32_t height,
                                                           int64_t* y, int64_t* x,
                                                           int64_t* length) {
  const auto w = static_cast<uint64_t>(width);
  const uint64_t pixels = w * static_cast<uint64_t>(height);
  const uint64_t frame_size = p2p::PackedSize(width, height);
  for (int64_t f = 0; f < count; ++f, packed += frame_size) {
    ForEachLitRun(packed, w, pixels, [&](uint64_t begin, uint64_t end) {
      *y++ = static_cast<int64_t>(begin / w);
      *x++ = static_cast<int64_t>(begin % w);
      *length++ = static_cast<int64_t>(end - begin);
    });
  }
}

}  // extern "C"
