#pragma once

// The record format of a fuzz input that holds a sequence of messages (a session of requests,
// a run of frames): each record is a 2-byte little-endian length followed by that many bytes;
// a last record shorter than its length takes the bytes that remain. The corpus recorder
// writes it, the fuzz targets read it.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace pong::fuzz {

// Reads the records of an input one at a time.
class RecordReader {
 public:
  explicit RecordReader(std::span<const uint8_t> input) : input_(input) {}

  // The next record into `record`; false when the input is exhausted.
  bool Next(std::span<const uint8_t>& record) {
    if (input_.size() < 2) return false;
    const size_t length = input_[0] | static_cast<size_t>(input_[1]) << 8;
    input_ = input_.subspan(2);
    const size_t taken = length < input_.size() ? length : input_.size();
    record = input_.first(taken);
    input_ = input_.subspan(taken);
    return true;
  }

 private:
  std::span<const uint8_t> input_;
};

// Appends `record` (at most 65,535 bytes, longer ones are cut) to `out` as one record.
inline void AppendRecord(std::string_view record, std::string& out) {
  const size_t length = record.size() < 0xffff ? record.size() : 0xffff;
  out.push_back(static_cast<char>(length & 0xff));
  out.push_back(static_cast<char>(length >> 8));
  out.append(record.substr(0, length));
}

}  // namespace pong::fuzz
