// Fuzzes the Python client's compiled ROW_DELTA decoder (client/python/native/row_delta.h,
// which Python loads uninstrumented, so only this target runs it under the sanitizers)
// against the C++ client's decoder (DecodeFrame for the ROW_RUNS key frames, ApplyRowDelta for
// the deltas, pong/client/frame_decoding.h), over two batches of frames for the same few small
// worlds, the second taken onto what the first left.
// An input is: width (1 byte, 1..64), height (1 byte, 1..32), worlds (1 byte, 1..4), then for
// each batch and world: a kind byte (its value mod 3: 0 neither a key frame nor a delta, 1 a
// ROW_RUNS key frame, 2 a ROW_DELTA frame; its top bit set: the frame is one pixel wider than
// the world), a number byte (below 128: the number after the one the world holds; else that
// value less 128), a size byte (at most the bytes left) and the frame's data.
// Besides "never crashes": PongRowDeltaTake takes a frame exactly when the C++ client's model
// of a world does (a key frame that decodes; a delta of the world's size numbered one after
// the frame held, that applies), leaves the frames it does not take as they were, numbers the
// worlds as the model does, counts the bad frames and names the first; PongRowDeltaSplice
// takes the same frames and holds ROW_RUNS data that checks and decodes to the same frames,
// with its run counts, into an output buffer of exactly the size its header asks for.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "client/python/native/row_delta.h"
#include "pong/client/frame_decoding.h"
#include "pong/common/bit_frame.h"
#include "pong/common/check.h"
#include "pong/v1/pong.pb.h"

namespace {

constexpr int kBatches = 2;

// The input's bytes in order; 0 past its end.
class Input {
 public:
  Input(const uint8_t* data, size_t size) : at_(data), end_(data + size) {}
  uint8_t Byte() { return at_ < end_ ? *at_++ : 0; }
  // Up to `size` bytes, fewer where the input ends.
  std::string Bytes(size_t size) {
    const size_t n = std::min(size, static_cast<size_t>(end_ - at_));
    std::string bytes(reinterpret_cast<const char*>(at_), n);
    at_ += n;
    return bytes;
  }

 private:
  const uint8_t* at_;
  const uint8_t* end_;
};

// One batch's frames as the decoders take them.
struct Batch {
  std::string data;  // the frames back to back
  std::vector<int64_t> sizes;
  std::vector<int32_t> kinds;
  std::vector<int64_t> widths;
  std::vector<int64_t> heights;
  std::vector<uint64_t> numbers;

  PongRowDeltaBatch View() const {
    return PongRowDeltaBatch{reinterpret_cast<const uint8_t*>(data.data()),
                             sizes.data(),
                             kinds.data(),
                             widths.data(),
                             heights.data(),
                             numbers.data(),
                             static_cast<int64_t>(sizes.size())};
  }
};

// A world as the C++ client keeps it: its packed frame and the number of the frame held
// (0: none, so no delta has a base).
struct World {
  std::vector<uint8_t> packed;
  uint64_t number = 0;
};

// Takes frame f of `batch` onto `world` as the C++ client would; whether it was taken.
bool TakeInModel(const Batch& batch, size_t f, size_t offset, int width, int height, World& world) {
  const bool taken = [&] {
    const int32_t kind = batch.kinds[f];
    if (kind != kPongRowDeltaKeyFrame && kind != kPongRowDeltaDelta) return false;
    if (batch.widths[f] != width || batch.heights[f] != height) return false;
    pong::v1::Frame wire;
    wire.set_width(static_cast<uint32_t>(width));
    wire.set_height(static_cast<uint32_t>(height));
    wire.set_number(batch.numbers[f]);
    wire.set_data(batch.data.substr(offset, static_cast<size_t>(batch.sizes[f])));
    if (kind == kPongRowDeltaKeyFrame) {
      wire.set_encoding(pong::v1::FRAME_ENCODING_ROW_RUNS);
      p2p::BitFrame frame;
      if (!pong::client::DecodeFrame(wire, frame).ok()) return false;
      world.packed.assign(frame.bytes().begin(), frame.bytes().end());
      return true;
    }
    if (world.number == 0 || world.number + 1 != batch.numbers[f]) return false;
    wire.set_encoding(pong::v1::FRAME_ENCODING_ROW_DELTA);
    return pong::client::ApplyRowDelta(wire, world.packed).ok();
  }();
  world.number = taken ? batch.numbers[f] : 0;
  return taken;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Input input(data, size);
  const int width = 1 + input.Byte() % 64;
  const int height = 1 + input.Byte() % 32;
  const size_t worlds = 1 + input.Byte() % 4;
  const size_t frame_size = p2p::PackedSize(width, height);

  std::vector<World> model(worlds);
  for (World& world : model) world.packed.assign(frame_size, 0);
  // PongRowDeltaTake's worlds: their frames back to back, and their numbers.
  std::vector<uint8_t> frames(worlds * frame_size, 0);
  std::vector<uint64_t> numbers(worlds, 0);
  // PongRowDeltaSplice's worlds: ROW_RUNS data back to back (none held at first).
  std::string held_data;
  std::vector<int64_t> held_sizes(worlds, 0);
  std::vector<int64_t> held_runs(worlds, 0);
  std::vector<uint64_t> held_numbers(worlds, 0);

  for (int b = 0; b < kBatches; ++b) {
    Batch batch;
    for (size_t f = 0; f < worlds; ++f) {
      const uint8_t kind = input.Byte();
      const uint8_t number = input.Byte();
      const std::string frame = input.Bytes(input.Byte());
      batch.kinds.push_back(kind % 3);
      batch.widths.push_back(width + ((kind & 0x80) != 0 ? 1 : 0));
      batch.heights.push_back(height);
      batch.numbers.push_back(number < 128 ? model[f].number + 1 : number - 128u);
      batch.sizes.push_back(static_cast<int64_t>(frame.size()));
      batch.data += frame;
    }
    const PongRowDeltaBatch view = batch.View();

    std::vector<bool> taken(worlds);
    int64_t bad = 0;
    int64_t first_bad = -1;
    size_t offset = 0;
    for (size_t f = 0; f < worlds; ++f) {
      taken[f] = TakeInModel(batch, f, offset, width, height, model[f]);
      if (!taken[f] && bad++ == 0) first_bad = static_cast<int64_t>(f);
      offset += static_cast<size_t>(batch.sizes[f]);
    }

    std::vector<int32_t> faults(worlds, -1);
    PongRowRunsError error{};
    const int64_t take_bad = PongRowDeltaTake(&view, width, height, frames.data(), numbers.data(),
                                              faults.data(), &error);
    P2P_CHECK(take_bad == bad);
    for (size_t f = 0; f < worlds; ++f) {
      P2P_CHECK((faults[f] == kPongRowRunsOk) == taken[f]);
      P2P_CHECK(numbers[f] == model[f].number);
      P2P_CHECK(std::equal(model[f].packed.begin(), model[f].packed.end(),
                           frames.begin() + static_cast<std::ptrdiff_t>(f * frame_size)));
    }
    if (bad > 0) {
      const auto first = static_cast<size_t>(first_bad);
      P2P_CHECK(error.frame == first_bad && error.fault == faults[first] &&
                error.size == batch.sizes[first]);
    }

    // The Splice variant, into a buffer of exactly the bytes its header asks for.
    const size_t out_bytes = held_data.size() + batch.data.size();
    const auto out_data = std::make_unique<uint8_t[]>(std::max<size_t>(out_bytes, 1));
    std::vector<int64_t> out_sizes(worlds, -1);
    std::vector<int64_t> out_runs(worlds, -1);
    std::vector<uint64_t> out_numbers(worlds, 1);
    const PongRowDeltaHeld held{reinterpret_cast<uint8_t*>(held_data.data()), held_sizes.data(),
                                held_runs.data(), held_numbers.data(),
                                static_cast<int64_t>(held_data.size())};
    PongRowDeltaHeld out{out_data.get(), out_sizes.data(), out_runs.data(), out_numbers.data(), -1};
    std::vector<int32_t> splice_faults(worlds, -1);
    PongRowRunsError splice_error{};
    const int64_t splice_bad =
        PongRowDeltaSplice(&view, width, height, &held, &out, splice_faults.data(), &splice_error);
    P2P_CHECK(splice_bad == bad && splice_faults == faults && out_numbers == numbers);
    P2P_CHECK(out.bytes >= 0 && static_cast<size_t>(out.bytes) <= out_bytes);
    if (bad > 0) {
      P2P_CHECK(splice_error.frame == error.frame && splice_error.fault == error.fault &&
                splice_error.size == error.size);
    }
    const uint8_t* at = out_data.get();
    for (size_t f = 0; f < worlds; ++f) {
      P2P_CHECK(out_sizes[f] >= 0);
      if (out_sizes[f] > 0) {
        // Held data checks as ROW_RUNS of the world's size, with the runs counted, and decodes
        // to PongRowDeltaTake's frame (a world that never took a frame holds none).
        int64_t frame_bytes = out_sizes[f];
        int64_t offsets[2] = {-1, -1};
        PongRowRunsError check{};
        P2P_CHECK(PongRowRunsCheck(at, &frame_bytes, 1, width, height, offsets, &check) ==
                  kPongRowRunsOk);
        P2P_CHECK(offsets[1] == out_runs[f]);
        std::vector<uint8_t> packed(frame_size, 0xee);
        PongRowRunsPacked(at, 1, width, height, packed.data());
        P2P_CHECK(std::equal(packed.begin(), packed.end(),
                             frames.begin() + static_cast<std::ptrdiff_t>(f * frame_size)));
      } else {
        // Never took a frame: no number, and PongRowDeltaTake's frame is as it began.
        P2P_CHECK(numbers[f] == 0);
        P2P_CHECK(std::all_of(frames.begin() + static_cast<std::ptrdiff_t>(f * frame_size),
                              frames.begin() + static_cast<std::ptrdiff_t>((f + 1) * frame_size),
                              [](uint8_t byte) { return byte == 0; }));
      }
      at += out_sizes[f];
    }
    P2P_CHECK(at == out_data.get() + out.bytes);
    held_data.assign(reinterpret_cast<const char*>(out_data.get()), static_cast<size_t>(out.bytes));
    held_sizes = out_sizes;
    held_runs = out_runs;
    held_numbers = out_numbers;
  }
  return 0;
}
