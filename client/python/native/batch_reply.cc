#include "client/python/native/batch_reply.h"

#include <cstddef>
#include <cstring>

#include "pong/v1/pong.pb.h"

namespace {

// protobuf's wire types that the reader handles; groups (3, 4) it declines.
constexpr uint64_t kVarint = 0;
constexpr uint64_t kFixed64 = 1;
constexpr uint64_t kLength = 2;
constexpr uint64_t kFixed32 = 5;

// pong.v1's field numbers, from the generated header's constants (the library uses nothing
// else of it and links no protobuf).
namespace v1 = pong::v1;
namespace response {
constexpr uint64_t kRequestId = v1::Response::kRequestIdFieldNumber;
constexpr uint64_t kBatch = v1::Response::kBatchFieldNumber;
// The other members of Response's `result` oneof: a reply holding one is not a batch's.
constexpr uint64_t kOtherResults[] = {
    v1::Response::kErrorFieldNumber,       v1::Response::kHandshakeFieldNumber,
    v1::Response::kCreateWorldFieldNumber, v1::Response::kObservationFieldNumber,
    v1::Response::kCloseWorldFieldNumber,  v1::Response::kListWorldsFieldNumber,
    v1::Response::kGroundTruthFieldNumber};
}  // namespace response
constexpr uint64_t kBatchReplyResults = v1::BatchReply::kResultsFieldNumber;
constexpr uint64_t kBatchResultError = v1::BatchResult::kErrorFieldNumber;
constexpr uint64_t kBatchResultObservation = v1::BatchResult::kObservationFieldNumber;
namespace observation {
constexpr uint64_t kWorldId = v1::Observation::kWorldIdFieldNumber;
constexpr uint64_t kFrame = v1::Observation::kFrameFieldNumber;
constexpr uint64_t kReward = v1::Observation::kRewardFieldNumber;
constexpr uint64_t kTerminated = v1::Observation::kTerminatedFieldNumber;
constexpr uint64_t kTruncated = v1::Observation::kTruncatedFieldNumber;
constexpr uint64_t kEpisode = v1::Observation::kEpisodeFieldNumber;
constexpr uint64_t kStep = v1::Observation::kStepFieldNumber;
}  // namespace observation
namespace frame {
constexpr uint64_t kWidth = v1::Frame::kWidthFieldNumber;
constexpr uint64_t kHeight = v1::Frame::kHeightFieldNumber;
constexpr uint64_t kEncoding = v1::Frame::kEncodingFieldNumber;
constexpr uint64_t kData = v1::Frame::kDataFieldNumber;
constexpr uint64_t kNumber = v1::Frame::kNumberFieldNumber;
}  // namespace frame

// A message's bytes, read front to back. Every read checks the bounds and returns false on
// what protobuf would refuse (or on what this reader leaves to protobuf).
class Reader {
 public:
  Reader(const uint8_t* begin, const uint8_t* end) : at_(begin), end_(end) {}

  bool Done() const { return at_ == end_; }

  // A varint of at most 10 bytes; bits past the 64th are dropped, as protobuf drops them.
  bool Varint(uint64_t& value) {
    value = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (at_ == end_) return false;
      const uint8_t byte = *at_++;
      value |= uint64_t{byte & 0x7fu} << shift;
      if (!(byte & 0x80u)) return true;
    }
    return false;
  }

  // A field's tag: its number (1 .. 2^29 - 1) and wire type. Tags longer than 5 bytes are
  // left to protobuf.
  bool Tag(uint64_t& number, uint64_t& wire_type) {
    const uint8_t* start = at_;
    uint64_t tag = 0;
    if (!Varint(tag) || at_ - start > 5 || tag > 0xffffffffu) return false;
    number = tag >> 3;
    wire_type = tag & 7u;
    return number != 0;
  }

  // A length-delimited field's bytes.
  bool Bytes(const uint8_t*& begin, const uint8_t*& end) {
    uint64_t length = 0;
    if (!Varint(length) || length > static_cast<uint64_t>(end_ - at_)) return false;
    begin = at_;
    at_ += length;
    end = at_;
    return true;
  }

  bool Double(double& value) {
    if (end_ - at_ < 8) return false;
    uint64_t bits = 0;
    for (int i = 7; i >= 0; --i) bits = bits << 8 | at_[i];  // little-endian on the wire
    std::memcpy(&value, &bits, sizeof value);
    at_ += 8;
    return true;
  }

  // Skips an unknown field's value.
  bool Skip(uint64_t wire_type) {
    uint64_t ignored = 0;
    const uint8_t* begin = nullptr;
    const uint8_t* end = nullptr;
    switch (wire_type) {
      case kVarint:
        return Varint(ignored);
      case kFixed64:
        return Advance(8);
      case kLength:
        return Bytes(begin, end);
      case kFixed32:
        return Advance(4);
      default:
        return false;
    }
  }

 private:
  bool Advance(ptrdiff_t bytes) {
    if (end_ - at_ < bytes) return false;
    at_ += bytes;
    return true;
  }

  const uint8_t* at_;
  const uint8_t* end_;
};

// Where PongBatchReplyRead writes (batch_reply.h), one entry per item.
struct Items {
  Items(void* values, uint8_t* flags, uint8_t* frame_data, int64_t count)
      : world_id(static_cast<uint64_t*>(values)),
        reward(reinterpret_cast<double*>(world_id + count)),
        episode(reinterpret_cast<int64_t*>(reward + count)),
        step(episode + count),
        width(step + count),
        height(width + count),
        encoding(height + count),
        data_size(encoding + count),
        number(reinterpret_cast<uint64_t*>(data_size + count)),
        terminated(flags),
        truncated(flags + count),
        data(frame_data) {}

  uint64_t* world_id;
  double* reward;
  int64_t* episode;
  int64_t* step;
  int64_t* width;
  int64_t* height;
  int64_t* encoding;
  int64_t* data_size;
  uint64_t* number;
  uint8_t* terminated;
  uint8_t* truncated;
  uint8_t* data;
};

// The batch being written: the next item's index and where its frame data goes.
struct Output {
  const Items* items;
  int64_t count;
  int64_t next = 0;
  int64_t data_bytes = 0;
};

bool ReadFrame(Reader reader, Output& out, int64_t item, const uint8_t*& data,
               const uint8_t*& data_end) {
  while (!reader.Done()) {
    uint64_t number = 0;
    uint64_t wire_type = 0;
    if (!reader.Tag(number, wire_type)) return false;
    uint64_t value = 0;
    switch (number) {
      case frame::kWidth:
      case frame::kHeight:
      case frame::kEncoding:
      case frame::kNumber:
        if (wire_type != kVarint || !reader.Varint(value)) return false;
        if (number == frame::kNumber) {
          out.items->number[item] = value;
        } else if (number == frame::kWidth) {
          out.items->width[item] = static_cast<uint32_t>(value);
        } else if (number == frame::kHeight) {
          out.items->height[item] = static_cast<uint32_t>(value);
        } else {  // an open enum: the int32 sent
          out.items->encoding[item] = static_cast<int32_t>(static_cast<uint32_t>(value));
        }
        break;
      case frame::kData:
        if (wire_type != kLength || !reader.Bytes(data, data_end)) return false;
        break;
      default:
        if (!reader.Skip(wire_type)) return false;
    }
  }
  return true;
}

bool ReadObservation(Reader reader, Output& out) {
  if (out.next == out.count) return false;
  const int64_t item = out.next++;
  const Items& items = *out.items;
  items.world_id[item] = 0;
  items.reward[item] = 0.0;
  items.terminated[item] = items.truncated[item] = 0;
  items.episode[item] = items.step[item] = 0;
  items.width[item] = items.height[item] = items.encoding[item] = 0;
  items.number[item] = 0;
  const uint8_t* data = nullptr;
  const uint8_t* data_end = nullptr;
  bool has_frame = false;
  while (!reader.Done()) {
    uint64_t number = 0;
    uint64_t wire_type = 0;
    if (!reader.Tag(number, wire_type)) return false;
    uint64_t value = 0;
    const uint8_t* begin = nullptr;
    const uint8_t* end = nullptr;
    switch (number) {
      case observation::kWorldId:
      case observation::kTerminated:
      case observation::kTruncated:
      case observation::kEpisode:
      case observation::kStep:
        if (wire_type != kVarint || !reader.Varint(value)) return false;
        if (number == observation::kWorldId) {
          items.world_id[item] = value;
        } else if (number == observation::kTerminated) {
          items.terminated[item] = value != 0;
        } else if (number == observation::kTruncated) {
          items.truncated[item] = value != 0;
        } else if (number == observation::kEpisode) {
          items.episode[item] = static_cast<uint32_t>(value);
        } else {
          items.step[item] = static_cast<uint32_t>(value);
        }
        break;
      case observation::kReward:
        if (wire_type != kFixed64 || !reader.Double(items.reward[item])) return false;
        break;
      case observation::kFrame:
        // A second Frame would be merged into the first: left to protobuf.
        if (wire_type != kLength || has_frame || !reader.Bytes(begin, end) ||
            !ReadFrame(Reader(begin, end), out, item, data, data_end)) {
          return false;
        }
        has_frame = true;
        break;
      default:
        if (!reader.Skip(wire_type)) return false;
    }
  }
  const int64_t size = data == nullptr ? 0 : data_end - data;
  if (size > 0) std::memcpy(items.data + out.data_bytes, data, static_cast<size_t>(size));
  items.data_size[item] = size;
  out.data_bytes += size;
  return true;
}

bool ReadResult(Reader reader, Output& out) {
  bool read = false;
  while (!reader.Done()) {
    uint64_t number = 0;
    uint64_t wire_type = 0;
    if (!reader.Tag(number, wire_type)) return false;
    const uint8_t* begin = nullptr;
    const uint8_t* end = nullptr;
    if (number == kBatchResultError) return false;  // an item's error: protobuf names it
    if (number == kBatchResultObservation) {
      if (wire_type != kLength || read || !reader.Bytes(begin, end) ||
          !ReadObservation(Reader(begin, end), out)) {
        return false;
      }
      read = true;
    } else if (!reader.Skip(wire_type)) {
      return false;
    }
  }
  return read;  // a result with neither an observation nor an error is left to protobuf
}

bool ReadBatchReply(Reader reader, Output& out) {
  while (!reader.Done()) {
    uint64_t number = 0;
    uint64_t wire_type = 0;
    if (!reader.Tag(number, wire_type)) return false;
    const uint8_t* begin = nullptr;
    const uint8_t* end = nullptr;
    if (number == kBatchReplyResults) {
      if (wire_type != kLength || !reader.Bytes(begin, end) ||
          !ReadResult(Reader(begin, end), out)) {
        return false;
      }
    } else if (!reader.Skip(wire_type)) {
      return false;
    }
  }
  return true;
}

bool IsOtherResult(uint64_t number) {
  for (const uint64_t other : response::kOtherResults) {
    if (number == other) return true;
  }
  return false;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int64_t PongBatchReplyRead(
    const uint8_t* reply, int64_t size, uint64_t request_id, int64_t count, void* values,
    uint8_t* flags, uint8_t* data) {
  if (size < 0 || count < 0) return -1;
  const Items items(values, flags, data, count);
  Reader reader(reply, reply + size);
  Output out{&items, count};
  uint64_t id = 0;
  bool batch = false;
  while (!reader.Done()) {
    uint64_t number = 0;
    uint64_t wire_type = 0;
    if (!reader.Tag(number, wire_type)) return -1;
    const uint8_t* begin = nullptr;
    const uint8_t* end = nullptr;
    if (number == response::kRequestId) {
      if (wire_type != kVarint || !reader.Varint(id)) return -1;
    } else if (number == response::kBatch) {
      // A second BatchReply is merged into the first, its results appended: read on.
      if (wire_type != kLength || !reader.Bytes(begin, end) ||
          !ReadBatchReply(Reader(begin, end), out)) {
        return -1;
      }
      batch = true;
    } else if (IsOtherResult(number) || !reader.Skip(wire_type)) {
      return -1;
    }
  }
  if (!batch || id != request_id || out.next != count) return -1;
  return out.data_bytes;
}
