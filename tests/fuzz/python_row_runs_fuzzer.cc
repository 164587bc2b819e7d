// Fuzzes the Python client's compiled ROW_RUNS decoder (client/python/native, which Python
// loads uninstrumented, so only this target runs it under the sanitizers) against the C++
// client's decoder (pong/client/frame_decoding.h), on batches of two frames of one small size.
// An input is: width (1 byte, 1..64), height (1 byte, 1..32), the first frame's size (1 byte,
// at most the bytes left), then the two frames' data back to back.
// Besides "never crashes": PongRowRunsCheck accepts a batch exactly when DecodeFrame accepts
// both frames, and names the first frame DecodeFrame refuses; on an accepted batch the packed
// frames, the pixels and the runs of the three writers are DecodeFrame's frames;
// PongPackedPixels unpacks the packed frames into the same pixels; and PongPackedRuns finds
// maximal runs that paint those frames again.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "client/python/native/row_runs_decoder.h"
#include "pong/client/frame_decoding.h"
#include "pong/common/bit_frame.h"
#include "pong/common/check.h"
#include "pong/v1/pong.pb.h"

namespace {

constexpr int64_t kFrames = 2;

// Paints runs [begin, end) of y, x, length into a frame of width x height.
p2p::BitFrame Paint(int width, int height, const std::vector<int64_t>& y,
                    const std::vector<int64_t>& x, const std::vector<int64_t>& length,
                    int64_t begin, int64_t end) {
  p2p::BitFrame frame(width, height);
  for (int64_t j = begin; j < end; ++j) {
    const auto k = static_cast<size_t>(j);
    P2P_CHECK(y[k] >= 0 && y[k] < height && x[k] >= 0 && length[k] >= 1 &&
              x[k] + length[k] <= width);
    for (int64_t i = 0; i < length[k]; ++i) {
      frame.Set(static_cast<int>(x[k] + i), static_cast<int>(y[k]), true);
    }
  }
  return frame;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 3) return 0;
  const int width = 1 + data[0] % 64;
  const int height = 1 + data[1] % 32;
  const size_t rest = size - 3;
  const size_t first = std::min<size_t>(data[2], rest);
  const int64_t sizes[kFrames] = {static_cast<int64_t>(first), static_cast<int64_t>(rest - first)};
  const uint8_t* frames = data + 3;

  // The C++ client's verdict and frames.
  std::vector<p2p::BitFrame> decoded(kFrames);
  int64_t first_refused = -1;
  for (int64_t f = 0; f < kFrames; ++f) {
    pong::v1::Frame wire;
    wire.set_width(static_cast<uint32_t>(width));
    wire.set_height(static_cast<uint32_t>(height));
    wire.set_encoding(pong::v1::FRAME_ENCODING_ROW_RUNS);
    wire.set_data(reinterpret_cast<const char*>(frames) + (f == 0 ? 0 : first),
                  static_cast<size_t>(sizes[f]));
    if (!pong::client::DecodeFrame(wire, decoded[static_cast<size_t>(f)]).ok() &&
        first_refused < 0) {
      first_refused = f;
    }
  }

  std::vector<int64_t> offsets(kFrames + 1, -1);
  PongRowRunsError error{};
  const int32_t fault =
      PongRowRunsCheck(frames, sizes, kFrames, width, height, offsets.data(), &error);
  P2P_CHECK((fault == kPongRowRunsOk) == (first_refused < 0));
  if (fault != kPongRowRunsOk) {
    P2P_CHECK(error.fault == fault && error.frame == first_refused &&
              error.size == sizes[first_refused]);
    return 0;
  }
  P2P_CHECK(offsets[0] == 0);
  for (int64_t f = 0; f < kFrames; ++f) P2P_CHECK(offsets[f] <= offsets[f + 1]);

  const size_t packed_size = p2p::PackedSize(width, height);
  std::vector<uint8_t> packed(kFrames * packed_size, 0xee);
  PongRowRunsPacked(frames, kFrames, width, height, packed.data());
  std::vector<uint8_t> pixels(static_cast<size_t>(kFrames * width * height), 0xee);
  PongRowRunsPixels(frames, kFrames, width, height, pixels.data());
  std::vector<uint8_t> unpacked(pixels.size(), 0xee);
  PongPackedPixels(packed.data(), kFrames, width, height, unpacked.data());
  P2P_CHECK(unpacked == pixels);
  const auto runs = static_cast<size_t>(offsets[kFrames]);
  std::vector<int64_t> y(runs), x(runs), length(runs);
  PongRowRunsRuns(frames, kFrames, height, y.data(), x.data(), length.data());

  for (int64_t f = 0; f < kFrames; ++f) {
    const p2p::BitFrame& frame = decoded[static_cast<size_t>(f)];
    const auto bytes = frame.bytes();
    P2P_CHECK(std::equal(bytes.begin(), bytes.end(), packed.begin() + f * packed_size));
    for (int row = 0; row < height; ++row) {
      for (int col = 0; col < width; ++col) {
        const uint8_t pixel = pixels[static_cast<size_t>((f * height + row) * width + col)];
        P2P_CHECK(pixel == (frame.Get(col, row) ? 1 : 0));
      }
    }
    P2P_CHECK(Paint(width, height, y, x, length, offsets[f], offsets[f + 1]) == frame);
  }

  // The maximal runs of the packed frames: they paint the same frames, and no two touch.
  std::vector<int64_t> packed_offsets(kFrames + 1, -1);
  PongPackedRunsCount(packed.data(), kFrames, width, height, packed_offsets.data());
  const auto maximal = static_cast<size_t>(packed_offsets[kFrames]);
  std::vector<int64_t> my(maximal), mx(maximal), mlength(maximal);
  PongPackedRuns(packed.data(), kFrames, width, height, my.data(), mx.data(), mlength.data());
  for (int64_t f = 0; f < kFrames; ++f) {
    const auto begin = packed_offsets[f];
    const auto end = packed_offsets[f + 1];
    P2P_CHECK(Paint(width, height, my, mx, mlength, begin, end) == decoded[static_cast<size_t>(f)]);
    for (int64_t j = begin + 1; j < end; ++j) {
      const auto k = static_cast<size_t>(j);
      P2P_CHECK(my[k] != my[k - 1] || mx[k] > mx[k - 1] + mlength[k - 1]);
    }
  }
  return 0;
}
