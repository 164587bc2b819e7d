#include "client/frame_decoding.h"

#include <fmt/format.h>

#include <cstring>
#include <span>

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

}  // namespace

p2p::Status DecodeFrame(const pong::v1::Frame& wire, p2p::BitFrame& out) {
  if (auto s = CheckFrame(wire); !s.ok()) return s;
  const int w = static_cast<int>(wire.width());
  const int h = static_cast<int>(wire.height());
  const std::string& data = wire.data();
  if (IsPacked(wire.encoding())) {
    out.Assign(w, h, std::span(reinterpret_cast<const uint8_t*>(data.data()), data.size()));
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
  } else {
    packed.resize(p2p::PackedSize(static_cast<int>(wire.width()), static_cast<int>(wire.height())));
    PackBytes(wire.data(), std::span(reinterpret_cast<uint8_t*>(packed.data()), packed.size()));
  }
  return p2p::Status::Ok();
}

}  // namespace pong::client
