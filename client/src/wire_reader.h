#pragma once

// WireReader: reads protobuf's wire format (varints, field tags, length-delimited fields) from
// a byte span, for the client's own parsers: FRAME_ENCODING_ROW_RUNS frames (varints) and
// replies (client/src/response_parser.h, read into reused messages). Internal to pong::client.

#include <cstdint>
#include <string_view>

namespace pong::client {

enum class VarintRead { kOk, kTruncated, kTooLong };

// Reads the base-128 varint at `bytes[at]` of at most `max_bytes` bytes into `value` and
// advances `at` past it; on failure `at` and `value` are unspecified.
inline VarintRead ReadVarint(std::string_view bytes, size_t& at, uint64_t& value,
                             int max_bytes = 10) {
  value = 0;
  for (int i = 0; i < max_bytes; ++i) {
    if (at >= bytes.size()) return VarintRead::kTruncated;
    const auto byte = static_cast<uint8_t>(bytes[at++]);
    value |= static_cast<uint64_t>(byte & 0x7f) << (7 * i);
    if ((byte & 0x80) == 0) return VarintRead::kOk;
  }
  return VarintRead::kTooLong;
}

// One message's fields in order. Next() reads a field: its number, and for a varint field its
// value, for a length-delimited one its bytes; fixed-width fields are skipped over. False at
// the end of the message and on malformed input (then failed() is true).
class WireReader {
 public:
  explicit WireReader(std::string_view bytes) : bytes_(bytes) {}

  struct Field {
    uint32_t number = 0;
    uint64_t varint = 0;     // a varint field's value
    std::string_view bytes;  // a length-delimited field's bytes
    bool length_delimited = false;
  };

  bool Next(Field& field) {
    if (at_ >= bytes_.size()) return false;
    uint64_t tag = 0;
    if (ReadVarint(bytes_, at_, tag) != VarintRead::kOk) return Fail();
    field.number = static_cast<uint32_t>(tag >> 3);
    field.length_delimited = false;
    switch (tag & 7) {
      case 0:  // varint
        return ReadVarint(bytes_, at_, field.varint) == VarintRead::kOk || Fail();
      case 1:  // 64-bit
        return Advance(8);
      case 2: {  // length-delimited
        uint64_t length = 0;
        if (ReadVarint(bytes_, at_, length) != VarintRead::kOk) return Fail();
        if (length > bytes_.size() - at_) return Fail();
        field.bytes = bytes_.substr(at_, length);
        field.length_delimited = true;
        at_ += length;
        return true;
      }
      case 5:  // 32-bit
        return Advance(4);
      default:  // groups (deprecated) and invalid wire types
        return Fail();
    }
  }

  bool failed() const { return failed_; }

 private:
  bool Advance(size_t n) {
    if (n > bytes_.size() - at_) return Fail();
    at_ += n;
    return true;
  }
  bool Fail() {
    failed_ = true;
    return false;
  }

  std::string_view bytes_;
  size_t at_ = 0;
  bool failed_ = false;
};

}  // namespace pong::client
