#include "web/frame_message.h"

#include <bit>
#include <cstring>

namespace pong::web {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the frame header is written as the host's bytes, which must be little-endian");

template <typename T>
void Put(std::string& out, size_t offset, T value) {
  std::memcpy(out.data() + offset, &value, sizeof(T));
}

}  // namespace

std::string EncodeFrameMessage(uint16_t source, const pong::v1::StreamFrame& frame,
                               double received_ms) {
  const auto& obs = frame.observation();
  const auto& wire = obs.frame();
  std::string out(kFrameHeaderBytes + wire.data().size(), '\0');
  const int encoding = wire.encoding() == pong::v1::FRAME_ENCODING_UNSPECIFIED
                           ? pong::v1::FRAME_ENCODING_PACKED_BITS
                           : wire.encoding();
  Put<uint8_t>(out, 0, kFrameMessageKind);
  Put(out, 1, static_cast<uint8_t>(encoding));
  Put(out, 2, static_cast<uint8_t>(frame.action()));
  Put(out, 3, static_cast<uint8_t>((obs.terminated() ? 1 : 0) | (obs.truncated() ? 2 : 0)));
  Put(out, 4, source);
  Put(out, 6, static_cast<uint16_t>(wire.width()));
  Put(out, 8, static_cast<uint16_t>(wire.height()));
  Put(out, 12, obs.episode());
  Put(out, 16, obs.step());
  Put(out, 24, obs.world_id());
  Put(out, 32, obs.reward());
  Put(out, 40, received_ms);
  std::memcpy(out.data() + kFrameHeaderBytes, wire.data().data(), wire.data().size());
  return out;
}

}  // namespace pong::web
