#include "pong/client/frame_decoding.h"

#include <fmt/format.h>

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

// Ok when `wire` can be decoded: a sane size, a known encoding, data of the size they imply.
p2p::Status CheckFrame(const pong::v1::Frame& wire) {
  const uint32_t w = wire.width();
  const uint32_t h = wire.height();
  if (w == 0 || h == 0 || w > kMaxSide || h > kMaxSide) {
    return p2p::InvalidArgument(fmt::format("frame has a bad size {} x {}", w, h));
  }
  size_t expected = 0;
  if (wire.encoding() == pong::v1::FRAME_ENCODING_ROW_RUNS) {
    return p2p::Status::Ok();  // its data is checked as it is decoded (ForEachRun)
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

// Calls `on_run(begin, end)` for each run of ROW_RUNS `data` of a w x h frame, as the bit
// indices [begin, end) of its pixels, in order; kInvalidArgument naming what is wrong (and
// where) when `data` is not a valid encoding, after the runs before the fault.
template <typename OnRun>
p2p::Status ForEachRun(std::string_view data, uint32_t w, uint32_t h, OnRun on_run) {
  size_t at = 0;
  uint32_t y = 0;
  const auto bad = [&](std::string_view what) {
    return p2p::InvalidArgument(fmt::format(
        "FRAME_ENCODING_ROW_RUNS frame ({} x {}, {} bytes) is malformed at byte {}, row {}: {}", w,
        h, data.size(), at, y, what));
  };
  // The varint `what` into `value`; on failure `failure` says why (no Status is built on the
  // way: this runs for every byte of every frame).
  const char* failure = nullptr;
  const char* field = nullptr;
  const auto read = [&](uint64_t& value, const char* what) {
    // Almost every varint of a frame is one byte (counts, skips and lengths below 128).
    if (at < data.size() && static_cast<uint8_t>(data[at]) < 0x80) {
      value = static_cast<uint8_t>(data[at++]);
      return true;
    }
    const VarintRead result = ReadVarint(data, at, value, 5);
    if (result == VarintRead::kOk) return true;
    failure = result == VarintRead::kTruncated ? "the data ends inside {} (truncated)"
                                               : "{} is a varint longer than 5 bytes";
    field = what;
    return false;
  };
  const auto bad_varint = [&] { return bad(fmt::format(fmt::runtime(failure), field)); };
  for (; y < h; ++y) {
    uint64_t runs = 0;
    if (!read(runs, "the row's run count")) return bad_varint();
    if (runs > w) return bad(fmt::format("{} runs do not fit a row of width {}", runs, w));
    uint64_t x = 0;  // where the previous run of this row ended
    const uint64_t row = static_cast<uint64_t>(y) * w;
    for (uint64_t r = 0; r < runs; ++r) {
      uint64_t skip = 0;
      uint64_t length = 0;
      if (!read(skip, "a run's skip") || !read(length, "a run's length")) return bad_varint();
      if (length == 0) return bad(fmt::format("run {} has length 0", r));
      if (skip > w || length > w || x + skip + length > w) {
        return bad(
            fmt::format("run {} (skip {}, length {}) ends past the width {}", r, skip, length, w));
      }
      x += skip;
      on_run(row + x, row + x + length);
      x += length;
    }
  }
  if (at != data.size()) {
    return bad(fmt::format("{} bytes follow the last row", data.size() - at));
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

void ClearKeepingFrame(pong::v1::Observation& wire) {
  pong::v1::Frame* frame = wire.has_frame() ? wire.release_frame() : nullptr;
  wire.Clear();
  if (frame != nullptr) {
    frame->Clear();  // a cleared string keeps its capacity
    wire.set_allocated_frame(frame);
  }
}

}  // namespace pong::client
