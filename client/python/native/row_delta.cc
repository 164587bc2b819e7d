#include "client/python/native/row_delta.h"

#include <algorithm>
#include <cstddef>
#include <cstring>

#include "pong/common/bit_frame.h"

namespace {

// Values above this read as it, as in the ROW_RUNS decoder: no valid frame holds one, and
// every sum of a row's values then stays far inside uint64.
constexpr uint64_t kDeltaValueCap = uint64_t{1} << 29;

// One ROW_DELTA frame's bytes, read front to back with every bound checked.
class DeltaReader {
 public:
  DeltaReader(const uint8_t* data, int64_t size) : at_(data), end_(data + size) {}

  bool Done() const { return at_ == end_; }
  const uint8_t* At() const { return at_; }

  // The varint at the reader's place into `value`; kPongRowRunsOk, or the fault: the data ends
  // before it (kPongRowRunsEndsInsideRow), inside it, or it is longer than 5 bytes.
  int32_t Read(uint64_t& value) {
    if (at_ == end_) return kPongRowRunsEndsInsideRow;
    value = 0;
    for (int shift = 0; shift < 35; shift += 7) {
      if (at_ == end_) return kPongRowRunsVarintTruncated;
      const uint8_t byte = *at_++;
      value |= uint64_t{byte & 0x7fu} << shift;
      if (!(byte & 0x80u)) {
        value = std::min(value, kDeltaValueCap);
        return kPongRowRunsOk;
      }
    }
    return kPongRowRunsVarintTooLong;
  }

 private:
  const uint8_t* at_;
  const uint8_t* end_;
};

int32_t Fail(PongRowRunsError* error, int32_t fault, uint64_t row, uint64_t run = 0,
             uint64_t x = 0) {
  error->fault = fault;
  error->row = static_cast<int64_t>(std::min(row, kDeltaValueCap));
  error->run = static_cast<int64_t>(run);
  error->x = static_cast<int64_t>(std::min(x, kDeltaValueCap));
  return fault;
}

// Calls on_row(y) for each row a ROW_DELTA frame lists, then on_run(begin, end) for each of
// the row's runs as the bit indices [begin, end) of its pixels, then on_row_bytes(y, begin,
// end) with the row's bytes as ROW_RUNS writes a row; returns the first fault (in byte order)
// with its details in `*error`, after the rows before it.
template <typename OnRow, typename OnRun, typename OnRowBytes>
int32_t ForEachDeltaRow(const uint8_t* data, int64_t size, uint64_t width, uint64_t height,
                        PongRowRunsError* error, OnRow on_row, OnRun on_run,
                        OnRowBytes on_row_bytes) {
  DeltaReader reader(data, size);
  uint64_t next = 0;  // the row a skip of 0 lists: the one after the previous listed row
  while (!reader.Done()) {
    uint64_t skip = 0;
    if (const int32_t fault = reader.Read(skip)) return Fail(error, fault, next);
    const uint64_t y = next + skip;
    if (y >= height) return Fail(error, kPongRowDeltaPastHeight, y);
    on_row(y);
    const uint8_t* row_begin = reader.At();
    uint64_t runs = 0;
    if (const int32_t fault = reader.Read(runs)) return Fail(error, fault, y);
    uint64_t x = 0;  // where the row's previous run ended
    for (uint64_t r = 0; r < runs; ++r) {
      uint64_t run_skip = 0;
      uint64_t length = 0;
      if (const int32_t fault = reader.Read(run_skip)) return Fail(error, fault, y, r);
      if (const int32_t fault = reader.Read(length)) return Fail(error, fault, y, r);
      if (length == 0) return Fail(error, kPongRowRunsZeroLength, y, r);
      x += run_skip + length;
      if (x > width) return Fail(error, kPongRowRunsPastWidth, y, r, x);
      on_run(y * width + x - length, y * width + x);
    }
    on_row_bytes(y, row_begin, reader.At());
    next = y + 1;
  }
  return kPongRowRunsOk;
}

// Clears the bits [begin, end) (begin < end) of a packed frame, the inverse of SetPackedBits.
void ClearPackedBits(uint8_t* packed, uint64_t begin, uint64_t end) {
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

// Checks a ROW_DELTA frame whole; its fault, details in `*error`.
int32_t CheckDelta(const uint8_t* data, int64_t size, uint64_t w, uint64_t h,
                   PongRowRunsError* error) {
  return ForEachDeltaRow(
      data, size, w, h, error, [](uint64_t) {}, [](uint64_t, uint64_t) {},
      [](uint64_t, const uint8_t*, const uint8_t*) {});
}

// Takes one frame onto `packed`; its fault (0 when taken), details in `*error`.
int32_t TakeFrame(const uint8_t* data, int64_t size, int32_t kind, int32_t width, int32_t height,
                  uint8_t* packed, PongRowRunsError* error) {
  if (kind == kPongRowDeltaKeyFrame) {
    int64_t offsets[2];
    if (const int32_t fault = PongRowRunsCheck(data, &size, 1, width, height, offsets, error)) {
      return fault;
    }
    PongRowRunsPacked(data, 1, width, height, packed);
    return kPongRowRunsOk;
  }
  const auto w = static_cast<uint64_t>(width);
  const auto h = static_cast<uint64_t>(height);
  // Checked whole first, so that a malformed delta leaves the frame as it was; a delta is a
  // few bytes a changed row, so reading it twice costs little.
  if (const int32_t fault = CheckDelta(data, size, w, h, error)) return fault;
  // A row of a width that is not a multiple of 8 shares its first and last bytes with its
  // neighbours: only its own bits are cleared.
  return ForEachDeltaRow(
      data, size, w, h, error, [&](uint64_t y) { ClearPackedBits(packed, y * w, y * w + w); },
      [&](uint64_t begin, uint64_t end) { p2p::SetPackedBits(packed, begin, end); },
      [](uint64_t, const uint8_t*, const uint8_t*) {});
}

// Reads a varint of checked ROW_RUNS data (at most 5 bytes), advancing `at`.
inline uint64_t ReadChecked(const uint8_t*& at) {
  uint64_t value = *at & 0x7fu;
  for (int shift = 7; *at++ & 0x80u; shift += 7) value |= uint64_t{*at & 0x7fu} << shift;
  return value;
}

// Splices one frame into `out` as ROW_RUNS data: a key frame as it is, a delta's rows in
// place of those of `held` (the world's checked ROW_RUNS frame, `held_size` bytes); returns
// its fault (0 when taken, its size in `*out_size`), details in `*error`.
int32_t SpliceFrame(const uint8_t* data, int64_t size, int32_t kind, int32_t width, int32_t height,
                    const uint8_t* held, uint8_t* out, int64_t* out_size, PongRowRunsError* error) {
  if (kind == kPongRowDeltaKeyFrame) {
    int64_t offsets[2];
    if (const int32_t fault = PongRowRunsCheck(data, &size, 1, width, height, offsets, error)) {
      return fault;
    }
    std::memcpy(out, data, static_cast<size_t>(size));
    *out_size = size;
    return kPongRowRunsOk;
  }
  const auto w = static_cast<uint64_t>(width);
  const auto h = static_cast<uint64_t>(height);
  if (const int32_t fault = CheckDelta(data, size, w, h, error)) return fault;
  // `held` is read row by row up to each listed row: its rows before it are copied whole, its
  // listed row skipped and the delta's copied instead.
  const uint8_t* at = held;  // the start of held row `row`
  uint64_t row = 0;
  uint8_t* to = out;
  const auto skip_rows = [&](uint64_t until) {
    const uint8_t* from = at;
    for (; row < until; ++row) {
      for (uint64_t values = 2 * ReadChecked(at); values > 0; --values) ReadChecked(at);
    }
    return from;
  };
  ForEachDeltaRow(
      data, size, w, h, error, [](uint64_t) {}, [](uint64_t, uint64_t) {},
      [&](uint64_t y, const uint8_t* begin, const uint8_t* end) {
        const uint8_t* from = skip_rows(y);
        std::memcpy(to, from, static_cast<size_t>(at - from));
        to += at - from;
        skip_rows(y + 1);
        std::memcpy(to, begin, static_cast<size_t>(end - begin));
        to += end - begin;
      });
  const uint8_t* from = skip_rows(h);
  std::memcpy(to, from, static_cast<size_t>(at - from));
  to += at - from;
  *out_size = to - out;
  return kPongRowRunsOk;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int64_t PongRowDeltaTake(
    const uint8_t* data, const int64_t* sizes, const int32_t* kinds, int64_t count, int32_t width,
    int32_t height, uint8_t* frames, int32_t* faults, PongRowRunsError* error) {
  const size_t frame_size = p2p::PackedSize(width, height);
  int64_t bad = 0;
  PongRowRunsError first{};
  for (int64_t f = 0; f < count; ++f) {
    PongRowRunsError fault_of{};
    faults[f] = kinds[f] == kPongRowDeltaSkip
                    ? kPongRowRunsOk
                    : TakeFrame(data, sizes[f], kinds[f], width, height,
                                frames + static_cast<size_t>(f) * frame_size, &fault_of);
    if (faults[f] != kPongRowRunsOk && bad++ == 0) {
      first = fault_of;
      first.fault = faults[f];
      first.frame = f;
      first.size = sizes[f];
    }
    data += sizes[f];
  }
  *error = first;
  return bad;
}

extern "C" __attribute__((visibility("default"))) int64_t PongRowDeltaSplice(
    const uint8_t* data, const int64_t* sizes, const int32_t* kinds, int64_t count, int32_t width,
    int32_t height, const uint8_t* held, const int64_t* held_sizes, uint8_t* out,
    int64_t* out_sizes, int32_t* faults, PongRowRunsError* error) {
  int64_t bad = 0;
  PongRowRunsError first{};
  for (int64_t f = 0; f < count; ++f) {
    PongRowRunsError fault_of{};
    faults[f] = kinds[f] == kPongRowDeltaSkip ? kPongRowRunsOk
                                              : SpliceFrame(data, sizes[f], kinds[f], width, height,
                                                            held, out, &out_sizes[f], &fault_of);
    if (kinds[f] == kPongRowDeltaSkip || faults[f] != kPongRowRunsOk) {
      // Not taken: the world's held frame goes on as it was.
      std::memcpy(out, held, static_cast<size_t>(held_sizes[f]));
      out_sizes[f] = held_sizes[f];
    }
    if (faults[f] != kPongRowRunsOk && bad++ == 0) {
      first = fault_of;
      first.fault = faults[f];
      first.frame = f;
      first.size = sizes[f];
    }
    data += sizes[f];
    held += held_sizes[f];
    out += out_sizes[f];
  }
  *error = first;
  return bad;
}
