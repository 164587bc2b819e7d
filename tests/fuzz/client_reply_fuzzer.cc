// Fuzzes the C++ client's decoding of what a server sends: replies (Response, as Connection
// parses them: an Error through the server error mapping, an Observation through
// Observation::Take, the ground truth's background through DecodeFrame, each result of a
// batch), streamed frames (StreamFrame, as StreamSubscriber parses them) and bare frames of
// every encoding. The first byte of an input says which (modulo 3):
//   0  the rest is a serialized pong.v1.Response;
//   1  the rest is a serialized pong.v1.StreamFrame;
//   2  a Frame: width (2 bytes, little-endian), height (2 bytes), encoding (1 byte, any
//      value), then its data; small sizes, so that the fuzzer reaches frames that decode.
// Besides "never crashes": a frame that decodes has its stated size; DecodeFrame and
// TakeFrame agree on every frame; a failed Take leaves the observation as it was; every
// error maps to a status that is not Ok and names the server error.

#include <cstddef>
#include <cstdint>
#include <string>

#include <google/protobuf/stubs/logging.h>

#include "pong/client/frame_decoding.h"
#include "pong/client/observation.h"
#include "pong/client/server_error.h"
#include "pong/common/bit_frame.h"
#include "pong/common/check.h"
#include "pong/v1/pong.pb.h"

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

}  // namespace

// libprotobuf logs every string field that is not UTF-8 to stderr; the fuzzer makes many.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  switch (data[0] % 3) {
    case 0:
      CheckResponse(data + 1, size - 1);
      break;
    case 1:
      CheckStreamFrame(data + 1, size - 1);
      break;
    default:
      CheckBareFrame(data + 1, size - 1);
      break;
  }
  return 0;
}
