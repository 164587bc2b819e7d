// Fuzzes the C++ client's decoding of what a server sends: replies (Response, as Connection
// parses them: an Error through the server error mapping, an Observation through
// Observation::Take, the ground truth's background through DecodeFrame, each result of a
// batch), streamed frames (StreamFrame, as StreamSubscriber parses them) and bare frames of
// every encoding, and ROW_DELTA frames against a base. The first byte of an input says which
// (modulo 4):
//   0  the rest is a serialized pong.v1.Response;
//   1  the rest is a serialized pong.v1.StreamFrame;
//   2  a Frame: width (2 bytes, little-endian), height (2 bytes), encoding (1 byte, any
//      value), then its data; small sizes, so that the fuzzer reaches frames that decode;
//   3  a ROW_DELTA frame and its base: width - 1 and height - 1 (1 byte each, modulo 64), the
//      base's packed bytes (zeros where the input is shorter), then the delta's data.
// Besides "never crashes": a frame that decodes has its stated size; DecodeFrame and
// TakeFrame agree on every frame; a failed Take leaves the observation as it was; every
// error maps to a status that is not Ok and names the server error; ApplyRowDelta accepts
// exactly the deltas the reference decoder accepts (tests/server/row_delta_reference.h, with a
// decoder's rules only), gives its pixels, and leaves the base as it was when it refuses one;
// the client's frame cache (client/src/frame_cache.h) gives the same frame, and after a refused
// delta holds nothing and wants a full frame.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include <google/protobuf/stubs/logging.h>

#include "client/src/frame_cache.h"
#include "pong/client/frame_decoding.h"
#include "pong/client/observation.h"
#include "pong/client/server_error.h"
#include "pong/common/bit_frame.h"
#include "pong/common/check.h"
#include "pong/v1/pong.pb.h"
#include "tests/server/row_delta_reference.h"

namespace {

void CheckError(const pong::v1::Error& error) {
  const p2p::Status status = pong::client::StatusFromError(error);
  P2P_CHECK(!status.ok());
  P2P_CHECK(status.message().starts_with("server error "));
}

// Takes `wire` into an observation that already holds a frame (as a client's reused
// Observation does), then checks what it holds.
void CheckTake(pong::v1::Observation wire) {
  pong::client::Observation observation;
  pong::v1::Observation first;
  first.mutable_frame()->set_width(3);
  first.mutable_frame()->set_height(2);
  first.mutable_frame()->set_data(std::string(1, '\xa4'));
  P2P_CHECK(observation.Take(first).ok());
  const pong::v1::Frame frame = wire.frame();
  if (observation.Take(wire).ok()) {
    P2P_CHECK(observation.frame().width() == static_cast<int>(frame.width()));
    P2P_CHECK(observation.frame().height() == static_cast<int>(frame.height()));
    P2P_CHECK(observation.world_id == wire.world_id());
    // The last pixel lies in the last byte of the frame's storage: ASan checks it is there.
    static_cast<void>(
        observation.frame().Get(observation.frame().width() - 1, observation.frame().height() - 1));
  } else {
    P2P_CHECK(observation.frame().width() == 3 && observation.frame().height() == 2);
    P2P_CHECK(observation.frame().bytes()[0] == 0xa4);
  }
}

// DecodeFrame and TakeFrame accept the same frames and produce the same packed bytes.
void CheckFrame(const pong::v1::Frame& wire) {
  p2p::BitFrame decoded;
  const bool decodes = pong::client::DecodeFrame(wire, decoded).ok();
  pong::v1::Frame taken_wire = wire;
  std::string packed = "previous";
  const bool takes = pong::client::TakeFrame(taken_wire, packed).ok();
  P2P_CHECK(decodes == takes);
  if (!decodes) {
    P2P_CHECK(packed == "previous");
    return;
  }
  P2P_CHECK(decoded.width() == static_cast<int>(wire.width()) &&
            decoded.height() == static_cast<int>(wire.height()));
  P2P_CHECK(packed.size() == decoded.bytes().size());
  P2P_CHECK(packed.compare(0, packed.size(), reinterpret_cast<const char*>(decoded.bytes().data()),
                           decoded.bytes().size()) == 0);
}

void CheckResponse(const uint8_t* data, size_t size) {
  pong::v1::Response response;
  if (!response.ParseFromArray(data, static_cast<int>(size))) return;
  if (response.has_error()) CheckError(response.error());
  if (response.has_observation()) {
    CheckFrame(response.observation().frame());
    CheckTake(response.observation());
  }
  if (response.has_ground_truth()) CheckFrame(response.ground_truth().background());
  for (const pong::v1::BatchResult& result : response.batch().results()) {
    if (result.has_error()) CheckError(result.error());
    if (result.has_observation()) CheckTake(result.observation());
  }
}

void CheckStreamFrame(const uint8_t* data, size_t size) {
  pong::v1::StreamFrame frame;
  if (!frame.ParseFromArray(data, static_cast<int>(size))) return;
  CheckFrame(frame.observation().frame());
  CheckTake(frame.observation());
}

void CheckBareFrame(const uint8_t* data, size_t size) {
  if (size < 5) return;
  pong::v1::Frame frame;
  frame.set_width(data[0] | static_cast<uint32_t>(data[1]) << 8);
  frame.set_height(data[2] | static_cast<uint32_t>(data[3]) << 8);
  frame.set_encoding(static_cast<pong::v1::FrameEncoding>(data[4]));
  frame.set_data(reinterpret_cast<const char*>(data + 5), size - 5);
  CheckFrame(frame);
  pong::v1::Observation observation;
  *observation.mutable_frame() = frame;
  CheckTake(observation);
}

void CheckDelta(const uint8_t* data, size_t size) {
  if (size < 2) return;
  const uint32_t w = 1 + data[0] % 64u;
  const uint32_t h = 1 + data[1] % 64u;
  const size_t packed_size = p2p::PackedSize(static_cast<int>(w), static_cast<int>(h));
  std::string base(packed_size, '\0');
  const size_t given = std::min(packed_size, size - 2);
  base.replace(0, given, reinterpret_cast<const char*>(data + 2), given);
  // Bits past the last pixel are 0 in a packed frame.
  if (const uint64_t bits = static_cast<uint64_t>(w) * h; bits % 8 != 0) {
    base.back() = static_cast<char>(static_cast<uint8_t>(base.back()) &
                                    static_cast<uint8_t>(0xff00u >> (bits % 8)));
  }
  pong::v1::Frame delta;
  delta.set_width(w);
  delta.set_height(h);
  delta.set_encoding(pong::v1::FRAME_ENCODING_ROW_DELTA);
  delta.set_number(2);
  delta.set_data(reinterpret_cast<const char*>(data + 2 + given), size - 2 - given);

  const p2p::BitFrame base_frame(
      p2p::BitFrameView(static_cast<int>(w), static_cast<int>(h),
                        std::span(reinterpret_cast<const uint8_t*>(base.data()), base.size())));
  const p2p::Result<p2p::BitFrame> expected = pong::testing::ApplyRowDelta(
      base_frame, delta.data(), pong::testing::RowDeltaRules::kDecoder);
  const bool valid = expected.ok();

  std::string applied = base;
  const bool applies =
      pong::client::ApplyRowDelta(
          delta, std::span(reinterpret_cast<uint8_t*>(applied.data()), applied.size()))
          .ok();
  P2P_CHECK(applies == valid);
  if (!applies) P2P_CHECK(applied == base);
  const p2p::BitFrameView got(
      static_cast<int>(w), static_cast<int>(h),
      std::span(reinterpret_cast<const uint8_t*>(applied.data()), applied.size()));
  if (applies) P2P_CHECK(p2p::BitFrame(got) == *expected);

  // Through the cache: the base as the world's key frame 1, then the delta as frame 2.
  pong::client::FrameCache cache;
  pong::client::Observation observation;
  pong::v1::Observation key;
  key.set_world_id(1);
  key.mutable_frame()->set_width(w);
  key.mutable_frame()->set_height(h);
  key.mutable_frame()->set_encoding(pong::v1::FRAME_ENCODING_PACKED_BITS);
  key.mutable_frame()->set_number(1);
  key.mutable_frame()->set_data(base);
  P2P_CHECK(cache.Take(key, observation).ok());
  pong::v1::Observation step;
  step.set_world_id(1);
  step.set_step(1);
  *step.mutable_frame() = delta;
  const bool cached = cache.Take(step, observation).ok();
  P2P_CHECK(cached == applies);
  P2P_CHECK(cache.WantsFullFrame(1) == !cached);
  const std::span<const uint8_t> held = observation.frame().bytes();
  P2P_CHECK(std::string_view(reinterpret_cast<const char*>(held.data()), held.size()) ==
            (cached ? applied : base));
  P2P_CHECK(observation.step == (cached ? 1u : 0u));
}

}  // namespace

// libprotobuf logs every string field that is not UTF-8 to stderr; the fuzzer makes many.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  switch (data[0] % 4) {
    case 0:
      CheckResponse(data + 1, size - 1);
      break;
    case 1:
      CheckStreamFrame(data + 1, size - 1);
      break;
    case 2:
      CheckBareFrame(data + 1, size - 1);
      break;
    default:
      CheckDelta(data + 1, size - 1);
      break;
  }
  return 0;
}
