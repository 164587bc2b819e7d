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

int32_t FailAt(PongRowRunsError* error, int32_t fault, uint64_t row, uint64_t run = 0,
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
    if (const int32_t fault = reader.Read(skip)) return FailAt(error, fault, next);
    const uint64_t y = next + skip;
    if (y >= height) return FailAt(error, kPongRowDeltaPastHeight, y);
    on_row(y);
    const uint8_t* row_begin = reader.At();
    uint64_t runs = 0;
    if (const int32_t fault = reader.Read(runs)) return FailAt(error, fault, y);
    uint64_t x = 0;  // where the row's previous run ended
    for (uint64_t r = 0; r < runs; ++r) {
      uint64_t run_skip = 0;
      uint64_t length = 0;
      if (const int32_t fault = reader.Read(run_skip)) return FailAt(error, fault, y, r);
      if (const int32_t fault = reader.Read(length)) return FailAt(error, fault, y, r);
      if (length == 0) return FailAt(error, kPongRowRunsZeroLength, y, r);
      x += run_skip + length;
      if (x > width) return FailAt(error, kPongRowRunsPastWidth, y, r, x);
      on_run(y * width + x - length, y * width + x);
    }
    on_row_bytes(y, row_begin, reader.At());
    next = y + 1;
  }
  return kPongRowRunsOk;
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
      data, size, w, h, error, [&](uint64_t y) { p2p::ClearPackedBits(packed, y * w, y * w + w); },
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
// place of those of `held` (the world's checked ROW_RUNS frame); returns its fault (0 when
// taken, its size in `*out_size` and its run count in `*out_runs`), details in `*error`.
int32_t SpliceFrame(const uint8_t* data, int64_t size, int32_t kind, int32_t width, int32_t height,
                    const uint8_t* held, uint8_t* out, int64_t* out_size, int64_t* out_runs,
                    PongRowRunsError* error) {
  if (kind == kPongRowDeltaKeyFrame) {
    int64_t offsets[2];
    if (const int32_t fault = PongRowRunsCheck(data, &size, 1, width, height, offsets, error)) {
      return fault;
    }
    std::memcpy(out, data, static_cast<size_t>(size));
    *out_size = size;
    *out_runs = offsets[1];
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
  int64_t runs = 0;
  // Reads held rows up to `until`, counting their runs into `counted`; returns where they
  // began.
  const auto read_rows = [&](uint64_t until, int64_t& counted) {
    const uint8_t* from = at;
    for (; row < until; ++row) {
      const uint64_t row_runs = ReadChecked(at);
      counted += static_cast<int64_t>(row_runs);
      for (uint64_t values = 2 * row_runs; values > 0; --values) ReadChecked(at);
    }
    return from;
  };
  const auto copy_rows = [&](uint64_t until) {
    const uint8_t* from = read_rows(until, runs);
    std::memcpy(to, from, static_cast<size_t>(at - from));
    to += at - from;
  };
  int64_t replaced = 0;  // the runs of the held rows the delta replaces: not counted
  ForEachDeltaRow(
      data, size, w, h, error, [](uint64_t) {}, [&](uint64_t, uint64_t) { ++runs; },
      [&](uint64_t y, const uint8_t* begin, const uint8_t* end) {
        copy_rows(y);
        read_rows(y + 1, replaced);
        std::memcpy(to, begin, static_cast<size_t>(end - begin));
        to += end - begin;
      });
  copy_rows(h);
  *out_size = to - out;
  *out_runs = runs;
  return kPongRowRunsOk;
}

// What keeps frame f of a batch from being taken before its data is read: neither a key frame
// nor a delta, another size than the world's, or a delta against another frame than the held
// one (numbered `held`; 0 = none).
int32_t Precheck(int32_t kind, int64_t frame_width, int64_t frame_height, uint64_t number,
                 uint64_t held, int32_t width, int32_t height) {
  if (kind != kPongRowDeltaKeyFrame && kind != kPongRowDeltaDelta) return kPongRowDeltaNotAFrame;
  if (frame_width != width || frame_height != height) return kPongRowDeltaOtherSize;
  if (kind == kPongRowDeltaDelta && (held == 0 || held + 1 != number)) {
    return kPongRowDeltaOtherBase;
  }
  return kPongRowRunsOk;
}

// Keeps the first bad frame's details.
void Note(int32_t fault, const PongRowRunsError& fault_of, int64_t f, int64_t size, int64_t& bad,
          PongRowRunsError& first) {
  if (fault == kPongRowRunsOk || bad++ > 0) return;
  first = fault_of;
  first.fault = fault;
  first.frame = f;
  first.size = size;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int64_t PongRowDeltaTake(
    const PongRowDeltaBatch* batch, int32_t width, int32_t height, uint8_t* frames,
    uint64_t* numbers, int32_t* faults, PongRowRunsError* error) {
  const size_t frame_size = p2p::PackedSize(width, height);
  const uint8_t* data = batch->data;
  int64_t bad = 0;
  PongRowRunsError first{};
  for (int64_t f = 0; f < batch->count; ++f) {
    PongRowRunsError fault_of{};
    const int64_t size = batch->sizes[f];
    int32_t fault = Precheck(batch->kinds[f], batch->widths[f], batch->heights[f],
                             batch->numbers[f], numbers[f], width, height);
    if (fault == kPongRowRunsOk) {
      fault = TakeFrame(data, size, batch->kinds[f], width, height,
                        frames + static_cast<size_t>(f) * frame_size, &fault_of);
    }
    faults[f] = fault;
    numbers[f] = fault == kPongRowRunsOk ? batch->numbers[f] : 0;
    Note(fault, fault_of, f, size, bad, first);
    data += size;
  }
  *error = first;
  return bad;
}

extern "C" __attribute__((visibility("default"))) int64_t PongRowDeltaSplice(
    const PongRowDeltaBatch* batch, int32_t width, int32_t height, const PongRowDeltaHeld* held,
    PongRowDeltaHeld* out, int32_t* faults, PongRowRunsError* error) {
  const uint8_t* data = batch->data;
  const uint8_t* from = held->data;
  uint8_t* to = out->data;
  int64_t bad = 0;
  PongRowRunsError first{};
  for (int64_t f = 0; f < batch->count; ++f) {
    PongRowRunsError fault_of{};
    const int64_t size = batch->sizes[f];
    int32_t fault = Precheck(batch->kinds[f], batch->widths[f], batch->heights[f],
                             batch->numbers[f], held->numbers[f], width, height);
    if (fault == kPongRowRunsOk) {
      fault = SpliceFrame(data, size, batch->kinds[f], width, height, from, to, &out->sizes[f],
                          &out->runs[f], &fault_of);
    }
    if (fault != kPongRowRunsOk) {
      // Not taken: the world's held frame goes on as it was (its number not: it is no base).
      std::memcpy(to, from, static_cast<size_t>(held->sizes[f]));
      out->sizes[f] = held->sizes[f];
      out->runs[f] = held->runs[f];
    }
    faults[f] = fault;
    out->numbers[f] = fault == kPongRowRunsOk ? batch->numbers[f] : 0;
    Note(fault, fault_of, f, size, bad, first);
    data += size;
    from += held->sizes[f];
    to += out->sizes[f];
  }
  out->bytes = to - out->data;
  *error = first;
  return bad;
}
