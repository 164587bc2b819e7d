#include "pong/client/frame_decoding.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <span>
#include <string_view>

#include "client/src/wire_reader.h"

namespace pong::client {
namespace {

constexpr uint32_t kMaxSide = 1u << 14;

bool IsPacked(pong::v1::FrameEncoding encoding) {
  return encoding == pong::v1::FRAME_ENCODING_UNSPECIFIED ||
         encoding == pong::v1::FRAME_ENCODING_PACKED_BITS;
}

// Ok when `wire`'s size is sane: each side 1 .. kMaxSide.
p2p::Status CheckSize(const pong::v1::Frame& wire) {
  const uint32_t w = wire.width();
  const uint32_t h = wire.height();
  if (w == 0 || h == 0 || w > kMaxSide || h > kMaxSide) {
    return p2p::InvalidArgument(fmt::format("frame has a bad size {} x {}", w, h));
  }
  return p2p::Status::Ok();
}

// Ok when `wire` can be decoded: a sane size, a known encoding, data of the size they imply.
p2p::Status CheckFrame(const pong::v1::Frame& wire) {
  if (auto s = CheckSize(wire); !s.ok()) return s;
  const uint32_t w = wire.width();
  const uint32_t h = wire.height();
  size_t expected = 0;
  if (wire.encoding() == pong::v1::FRAME_ENCODING_ROW_RUNS) {
    return p2p::Status::Ok();  // its data is checked as it is decoded (ForEachRun)
  }
  if (wire.encoding() == pong::v1::FRAME_ENCODING_ROW_DELTA) {
    return p2p::InvalidArgument(fmt::format(
        "frame {} is FRAME_ENCODING_ROW_DELTA, the rows that changed since frame {}: it decodes "
        "only onto that frame (ApplyRowDelta; a Client keeps each world's last frame)",
        wire.number(), wire.number() == 0 ? 0 : wire.number() - 1));
  }
  if (IsPacked(wire.encoding())) {
    expected = p2p::PackedSize(static_cast<int>(w), static_cast<int>(h));
  } else if (wire.encoding() == pong::v1::FRAME_ENCODING_BYTES) {
    expected = static_cast<size_t>(w) * h;
  } else {
    return p2p::InvalidArgument(fmt::format("frame encoding {} is unknown to this client",
                                            static_cast<int>(wire.encoding())));
  }
  if (wire.data().size() != expected) {
    return p2p::InvalidArgument(
        fmt::format("frame data is {} bytes, which does not fit {} x {} in encoding {}",
                    wire.data().size(), w, h, pong::v1::FrameEncoding_Name(wire.encoding())));
  }
  return p2p::Status::Ok();
}

// Packs one byte per pixel (non-zero = on) into `packed`, which is zeroed first.
void PackBytes(const std::string& bytes, std::span<uint8_t> packed) {
  std::memset(packed.data(), 0, packed.size());
  for (size_t i = 0; i < bytes.size(); ++i) {
    if (bytes[i] != 0) packed[i >> 3] |= static_cast<uint8_t>(0x80u >> (i & 7));
  }
}

// Reads the varints of ROW_RUNS and ROW_DELTA data, one row at a time, and says what is wrong
// (and where) when the data is not a valid encoding: the message names the encoding, the byte
// and the row.
class RowReader {
 public:
  RowReader(std::string_view data, uint32_t w, uint32_t h, const char* encoding)
      : data_(data), w_(w), h_(h), encoding_(encoding) {}

  bool done() const { return at_ == data_.size(); }
  size_t left() const { return data_.size() - at_; }
  void set_row(uint32_t y) { y_ = y; }

  p2p::Status Bad(std::string_view what) const {
    return p2p::InvalidArgument(
        fmt::format("{} frame ({} x {}, {} bytes) is malformed at byte {}, row {}: {}", encoding_,
                    w_, h_, data_.size(), at_, y_, what));
  }
  // The error of the last failed Read.
  p2p::Status BadVarint() const { return Bad(fmt::format(fmt::runtime(failure_), field_)); }

  // The varint `what` into `value`; false on failure (no Status is built on the way: this runs
  // for every byte of every frame), then BadVarint says why.
  bool Read(uint64_t& value, const char* what) {
    // Almost every varint of a frame is one byte (counts, skips and lengths below 128).
    if (at_ < data_.size() && static_cast<uint8_t>(data_[at_]) < 0x80) {
      value = static_cast<uint8_t>(data_[at_++]);
      return true;
    }
    const VarintRead result = ReadVarint(data_, at_, value, 5);
    if (result == VarintRead::kOk) return true;
    failure_ = result == VarintRead::kTruncated ? "the data ends inside {} (truncated)"
                                                : "{} is a varint longer than 5 bytes";
    field_ = what;
    return false;
  }

  // Reads row row()'s runs (its run count, then its (skip, length) pairs), calling
  // `on_run(begin, end)` with the bit indices [begin, end) of each run's pixels, in order.
  template <typename OnRun>
  p2p::Status Row(OnRun& on_run) {
    uint64_t runs = 0;
    if (!Read(runs, "the row's run count")) return BadVarint();
    if (runs > w_) return Bad(fmt::format("{} runs do not fit a row of width {}", runs, w_));
    uint64_t x = 0;  // where the previous run of this row ended
    const uint64_t row = static_cast<uint64_t>(y_) * w_;
    for (uint64_t r = 0; r < runs; ++r) {
      uint64_t skip = 0;
      uint64_t length = 0;
      if (!Read(skip, "a run's skip") || !Read(length, "a run's length")) return BadVarint();
      if (length == 0) return Bad(fmt::format("run {} has length 0", r));
      if (skip > w_ || length > w_ || x + skip + length > w_) {
        return Bad(
            fmt::format("run {} (skip {}, length {}) ends past the width {}", r, skip, length, w_));
      }
      x += skip;
      on_run(row + x, row + x + length);
      x += length;
    }
    return p2p::Status::Ok();
  }

 private:
  std::string_view data_;
  uint32_t w_;
  uint32_t h_;
  const char* encoding_;
  size_t at_ = 0;
  uint32_t y_ = 0;
  const char* failure_ = nullptr;
  const char* field_ = nullptr;
};

// Calls `on_run(begin, end)` for each run of ROW_RUNS `data` of a w x h frame, as the bit
// indices [begin, end) of its pixels, in order; kInvalidArgument naming what is wrong (and
// where) when `data` is not a valid encoding, after the runs before the fault.
template <typename OnRun>
p2p::Status ForEachRun(std::string_view data, uint32_t w, uint32_t h, OnRun on_run) {
  RowReader reader(data, w, h, "FRAME_ENCODING_ROW_RUNS");
  for (uint32_t y = 0; y < h; ++y) {
    reader.set_row(y);
    if (auto s = reader.Row(on_run); !s.ok()) return s;
  }
  if (!reader.done()) {
    reader.set_row(h);
    return reader.Bad(fmt::format("{} bytes follow the last row", reader.left()));
  }
  return p2p::Status::Ok();
}

// Calls `on_row(y)` for each row ROW_DELTA `data` of a w x h frame lists, then `on_run(begin,
// end)` for each of that row's runs, as ForEachRun does; kInvalidArgument naming what is
// wrong (and where) when `data` is not a valid encoding (a row past the height among the
// faults of ForEachRun), after the rows before the fault.
template <typename OnRow, typename OnRun>
p2p::Status ForEachDeltaRow(std::string_view data, uint32_t w, uint32_t h, OnRow on_row,
                            OnRun on_run) {
  RowReader reader(data, w, h, "FRAME_ENCODING_ROW_DELTA");
  uint64_t next = 0;  // the row a skip of 0 lists: the row after the previous listed one
  while (!reader.done()) {
    uint64_t skip = 0;
    if (!reader.Read(skip, "a row's skip")) return reader.BadVarint();
    if (skip >= h || next + skip >= h) {
      return reader.Bad(
          fmt::format("row skip {} lists row {}, past the height {}", skip, next + skip, h));
    }
    const auto y = static_cast<uint32_t>(next + skip);
    reader.set_row(y);
    on_row(y);
    if (auto s = reader.Row(on_run); !s.ok()) return s;
    next = static_cast<uint64_t>(y) + 1;
  }
  return p2p::Status::Ok();
}

// Checks ROW_RUNS `wire` without drawing it.
p2p::Status CheckRowRuns(const pong::v1::Frame& wire) {
  return ForEachRun(wire.data(), wire.width(), wire.height(), [](uint64_t, uint64_t) {});
}

// Draws ROW_RUNS `wire` into `packed` (PackedSize bytes, zeroed here), checking it on the way:
// on an error `packed` holds the runs before the fault.
p2p::Status DrawRowRuns(const pong::v1::Frame& wire, std::span<uint8_t> packed) {
  std::memset(packed.data(), 0, packed.size());
  return ForEachRun(wire.data(), wire.width(), wire.height(), [&](uint64_t begin, uint64_t end) {
    p2p::SetPackedBits(packed.data(), begin, end);
  });
}

// Draws ROW_RUNS `wire` into `packed` in one pass: into a buffer of this thread's, swapped with
// `packed` once the whole frame has decoded, so a malformed frame leaves `packed` as it was. The
// buffers then alternate between the thread's frames, all of one size, so none is reallocated.
p2p::Status TakeRowRuns(const pong::v1::Frame& wire, std::string& packed) {
  thread_local std::string drawn;
  drawn.resize(p2p::PackedSize(static_cast<int>(wire.width()), static_cast<int>(wire.height())));
  if (auto s = DrawRowRuns(wire, std::span(reinterpret_cast<uint8_t*>(drawn.data()), drawn.size()));
      !s.ok()) {
    return s;
  }
  packed.swap(drawn);
  return p2p::Status::Ok();
}

}  // namespace

p2p::Status DecodeFrame(const pong::v1::Frame& wire, p2p::BitFrame& out) {
  if (auto s = CheckFrame(wire); !s.ok()) return s;
  const int w = static_cast<int>(wire.width());
  const int h = static_cast<int>(wire.height());
  const std::string& data = wire.data();
  if (IsPacked(wire.encoding())) {
    out.Assign(w, h, std::span(reinterpret_cast<const uint8_t*>(data.data()), data.size()));
  } else if (wire.encoding() == pong::v1::FRAME_ENCODING_ROW_RUNS) {
    if (auto s = CheckRowRuns(wire); !s.ok()) return s;
    if (out.width() != w || out.height() != h) out = p2p::BitFrame(w, h);
    return DrawRowRuns(wire, out.mutable_bytes());
  } else {
    if (out.width() != w || out.height() != h) out = p2p::BitFrame(w, h);
    PackBytes(data, out.mutable_bytes());
  }
  return p2p::Status::Ok();
}

p2p::Status TakeFrame(pong::v1::Frame& wire, std::string& packed) {
  if (auto s = CheckFrame(wire); !s.ok()) return s;
  if (IsPacked(wire.encoding())) {
    wire.mutable_data()->swap(packed);
  } else if (wire.encoding() == pong::v1::FRAME_ENCODING_ROW_RUNS) {
    return TakeRowRuns(wire, packed);
  } else {
    packed.resize(p2p::PackedSize(static_cast<int>(wire.width()), static_cast<int>(wire.height())));
    PackBytes(wire.data(), std::span(reinterpret_cast<uint8_t*>(packed.data()), packed.size()));
  }
  return p2p::Status::Ok();
}

p2p::Status ApplyRowDelta(const pong::v1::Frame& wire, std::span<uint8_t> base) {
  if (auto s = CheckSize(wire); !s.ok()) return s;
  const uint32_t w = wire.width();
  const uint32_t h = wire.height();
  if (wire.encoding() != pong::v1::FRAME_ENCODING_ROW_DELTA) {
    return p2p::InvalidArgument(
        fmt::format("frame {} is {}, not FRAME_ENCODING_ROW_DELTA: decode it with DecodeFrame",
                    wire.number(), pong::v1::FrameEncoding_Name(wire.encoding())));
  }
  const size_t size = p2p::PackedSize(static_cast<int>(w), static_cast<int>(h));
  if (base.size() != size) {
    return p2p::InvalidArgument(
        fmt::format("FRAME_ENCODING_ROW_DELTA frame {} is {} x {} ({} bytes packed), but its base "
                    "frame is {} bytes",
                    wire.number(), w, h, size, base.size()));
  }
  // Checked whole first, so that a malformed delta leaves the base as it was; the data is a few
  // bytes a changed row, so reading it twice costs little.
  if (auto s = ForEachDeltaRow(
          wire.data(), w, h, [](uint32_t) {}, [](uint64_t, uint64_t) {});
      !s.ok()) {
    return s;
  }
  uint8_t* packed = base.data();
  // A row of a width that is not a multiple of 8 shares its first and last bytes with its
  // neighbours: only its own bits are cleared.
  return ForEachDeltaRow(
      wire.data(), w, h,
      [&](uint32_t y) {
        const uint64_t begin = static_cast<uint64_t>(y) * w;
        p2p::ClearPackedBits(packed, begin, begin + w);
      },
      [&](uint64_t begin, uint64_t end) { p2p::SetPackedBits(packed, begin, end); });
}

void ClearKeepingFrame(pong::v1::Observation& wire) {
  pong::v1::Frame* frame = wire.has_frame() ? wire.release_frame() : nullptr;
  wire.Clear();
  if (frame != nullptr) {
    frame->Clear();  // a cleared string keeps its capacity
    wire.set_allocated_frame(frame);
  }
}

}  // namespace pong::client
