#include "server/codec.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <vector>

#include "pong/common/check.h"

namespace pong::server {
namespace {

p2p::Status CopyInt(const char* field, bool has, uint32_t value, int& out) {
  if (!has) return p2p::Status::Ok();
  if (value > static_cast<uint32_t>(std::numeric_limits<int>::max())) {
    return p2p::InvalidArgument(
        fmt::format("world config field '{}' = {} is too large", field, value));
  }
  out = static_cast<int>(value);
  return p2p::Status::Ok();
}

// Writes `value` as a protobuf base-128 varint at `out`; returns the end.
char* WriteVarint(uint64_t value, char* out) {
  while (value >= 0x80) {
    *out++ = static_cast<char>((value & 0x7f) | 0x80);
    value >>= 7;
  }
  *out++ = static_cast<char>(value);
  return out;
}

// Writes the runs of the rows [first_row, last_row) of a frame, in order, into a buffer of
// MaxEncodedFrameBytes: each row's run count goes before its runs, so a byte is held for it
// and widened in the rare case of 128 runs or more. With `row_ends`, row y's end is noted in
// row_ends[y], as an offset from `origin`.
class RowRunWriter {
 public:
  RowRunWriter(uint64_t width, uint64_t first_row, uint64_t last_row, char* buffer,
               uint32_t* row_ends, const char* origin)
      : width_(width),
        last_row_(last_row),
        out_(buffer),
        row_(first_row),
        row_begin_(first_row * width),
        row_ends_(row_ends),
        origin_(origin) {
    OpenRow();
  }

  // Adds the on pixels [begin, end) of the frame's bit index, splitting the run at row ends.
  // Bits past the last row (the packed layout's padding) are ignored.
  void AddRun(uint64_t begin, uint64_t end) {
    end = std::min(end, width_ * last_row_);
    while (begin < end) {
      while (begin >= row_begin_ + width_) NextRow();
      const uint64_t stop = std::min(end, row_begin_ + width_);
      out_ = WriteVarint(begin - previous_end_, out_);
      out_ = WriteVarint(stop - begin, out_);
      ++runs_;
      previous_end_ = stop;
      begin = stop;
    }
  }

  // Closes the last row with runs and writes 0 for every row after it; returns the end of
  // what was written.
  char* Finish() {
    while (row_ + 1 < last_row_) NextRow();
    CloseRow();
    return out_;
  }

 private:
  void OpenRow() {
    count_at_ = out_++;
    runs_ = 0;
    previous_end_ = row_begin_;
  }
  void CloseRow() {
    if (runs_ < 0x80) {
      *count_at_ = static_cast<char>(runs_);
    } else {
      char count[10];
      const size_t extra = static_cast<size_t>(WriteVarint(runs_, count) - count) - 1;
      std::memmove(count_at_ + 1 + extra, count_at_ + 1, static_cast<size_t>(out_ - count_at_ - 1));
      std::memcpy(count_at_, count, extra + 1);
      out_ += extra;
    }
    if (row_ends_ != nullptr) row_ends_[row_] = static_cast<uint32_t>(out_ - origin_);
  }
  void NextRow() {
    CloseRow();
    ++row_;
    row_begin_ += width_;
    OpenRow();
  }

  uint64_t width_;
  uint64_t last_row_;
  char* out_;
  uint64_t row_;
  uint64_t row_begin_;         // bit index of the current row's first pixel
  uint32_t* row_ends_;         // where each row's end is noted (nullptr: nowhere)
  const char* origin_;         // what row_ends_ are offsets from
  uint64_t previous_end_ = 0;  // bit index where the row's previous run ended
  uint64_t runs_ = 0;          // in the current row so far
  char* count_at_ = nullptr;   // where the current row's run count is written
};

// Whether the 64 bytes at `p` are all 0 (a loop the compiler turns into vector ORs).
bool AllOff(const uint8_t* p) {
  uint64_t any = 0;
  for (size_t i = 0; i < 8; ++i) {
    uint64_t v = 0;
    std::memcpy(&v, p + 8 * i, 8);
    any |= v;
  }
  return any == 0;
}

// Whether the 64 bytes at `a` and `b` are the same (vector XORs and ORs, as AllOff).
bool SameBlock(const uint8_t* a, const uint8_t* b) {
  uint64_t any = 0;
  for (size_t i = 0; i < 8; ++i) {
    uint64_t x = 0;
    uint64_t y = 0;
    std::memcpy(&x, a + 8 * i, 8);
    std::memcpy(&y, b + 8 * i, 8);
    any |= x ^ y;
  }
  return any == 0;
}

// The 64 pixels from bit index 64 * word on, the first in the most significant bit; bits past
// the frame's last byte are 0 (the packed layout zero-pads its last byte).
uint64_t LoadWord(std::span<const uint8_t> bytes, size_t word) {
  const size_t at = word * 8;
  uint64_t v = 0;
  if (at + 8 <= bytes.size()) {
    std::memcpy(&v, bytes.data() + at, 8);
  } else {
    uint8_t tail[8] = {};
    std::memcpy(tail, bytes.data() + at, bytes.size() - at);
    std::memcpy(&v, tail, 8);
  }
  if constexpr (std::endian::native == std::endian::little) v = __builtin_bswap64(v);
  return v;
}

// Writes the ROW_RUNS encoding of the rows [first_row, last_row) of `frame` at `out` and
// returns its end (row_ends and origin as for RowRunWriter). Scans the packed frame 64 bits
// at a time and skips all-off (or, inside a run, all-on) words, so the cost follows the number
// of runs, not of pixels.
char* EncodeRows(const p2p::BitFrame& frame, uint64_t first_row, uint64_t last_row, char* out,
                 uint32_t* row_ends, const char* origin) {
  const auto bytes = frame.bytes();
  const auto width = static_cast<uint64_t>(frame.width());
  const uint64_t begin = first_row * width;
  const uint64_t end = last_row * width;
  RowRunWriter writer(width, first_row, last_row, out, row_ends, origin);
  // The words holding the bits [begin, end); bits outside it are masked off as they are read.
  const size_t first_word = begin / 64;
  const size_t words = std::min((end + 63) / 64, (bytes.size() + 7) / 8);
  bool in_run = false;
  uint64_t run_begin = 0;
  for (size_t w = first_word; w < words; ++w) {
    // Outside a run, skip 64 all-off bytes at a time: most of a frame is off.
    if (!in_run) {
      while ((w + 8) * 8 <= bytes.size() && w + 8 <= words && AllOff(bytes.data() + w * 8)) {
        w += 8;
      }
      if (w >= words) break;
    }
    uint64_t v = LoadWord(bytes, w);
    const uint64_t base = uint64_t{w} * 64;
    if (base < begin) v &= ~uint64_t{0} >> (begin - base);
    if (base + 64 > end) v &= ~(~uint64_t{0} >> (end - base));
    // Nothing changes within this word: all off outside a run, all on inside one.
    if (v == (in_run ? ~uint64_t{0} : 0)) continue;
    int at = 0;  // bits of this word consumed so far
    while (at < 64) {
      // The bits from `at` on, shifted to the top, inverted inside a run so that the next
      // transition is the first set bit (the zeros shifted in count as "no transition").
      const uint64_t ahead = (in_run ? ~v : v) << at;
      if (ahead == 0) break;
      at += std::countl_zero(ahead);
      if (in_run) {
        writer.AddRun(run_begin, base + static_cast<uint64_t>(at));
      } else {
        run_begin = base + static_cast<uint64_t>(at);
      }
      in_run = !in_run;
    }
  }
  if (in_run) writer.AddRun(run_begin, end);
  return writer.Finish();
}

// A scratch buffer of this thread's of at least `bytes`, grown once: cheaper than growing an
// output string byte by byte, or zero-filling it to the largest size.
char* Scratch(uint64_t bytes) {
  thread_local std::vector<char> scratch;
  scratch.resize(std::max<size_t>(scratch.size(), bytes));
  return scratch.data();
}

}  // namespace

p2p::Result<world::WorldConfig> ConfigFromProto(const pong::v1::WorldConfig& o) {
  world::WorldConfig c;
  const p2p::Status ints[] = {
      CopyInt("width", o.has_width(), o.width(), c.width),
      CopyInt("height", o.has_height(), o.height(), c.height),
      CopyInt("wall_thickness", o.has_wall_thickness(), o.wall_thickness(), c.wall_thickness),
      CopyInt("paddle_width", o.has_paddle_width(), o.paddle_width(), c.paddle_width),
      CopyInt("paddle_height", o.has_paddle_height(), o.paddle_height(), c.paddle_height),
      CopyInt("paddle_margin", o.has_paddle_margin(), o.paddle_margin(), c.paddle_margin),
      CopyInt("paddle_speed", o.has_paddle_speed(), o.paddle_speed(), c.paddle_speed),
      CopyInt("puck_size", o.has_puck_size(), o.puck_size(), c.puck_size),
      CopyInt("max_steps", o.has_max_steps(), o.max_steps(), c.max_steps),
  };
  for (const auto& s : ints) {
    if (!s.ok()) return s;
  }
  if (o.has_puck_speed_x()) c.puck_speed_x = o.puck_speed_x();
  if (o.has_puck_vy_max()) c.puck_vy_max = o.puck_vy_max();
  if (o.has_random_x_direction()) c.random_x_direction = o.random_x_direction();
  if (o.has_english()) c.english = o.english();
  if (o.has_centre_band()) c.centre_band = o.centre_band();
  if (o.has_pixel_noise()) c.pixel_noise = o.pixel_noise();
  for (int i = 0; i < o.changes_size(); ++i) {
    const pong::v1::ScheduledChange& wire = o.changes(i);
    world::ScheduledChange ch;
    const std::string field = fmt::format("changes[{}].episode", i);
    if (p2p::Status s = CopyInt(field.c_str(), true, wire.episode(), ch.episode); !s.ok()) {
      return s;
    }
    switch (wire.change_case()) {
      case pong::v1::ScheduledChange::kSecondPuck:
        ch.kind = world::ChangeKind::kSecondPuck;
        break;
      case pong::v1::ScheduledChange::kObstacle: {
        ch.kind = world::ChangeKind::kObstacle;
        const pong::v1::Obstacle& b = wire.obstacle();
        const std::string prefix = fmt::format("changes[{}].obstacle.", i);
        const p2p::Status parts[] = {
            CopyInt((prefix + "x").c_str(), true, b.x(), ch.x),
            CopyInt((prefix + "y").c_str(), true, b.y(), ch.y),
            CopyInt((prefix + "width").c_str(), true, b.width(), ch.width),
            CopyInt((prefix + "height").c_str(), true, b.height(), ch.height),
        };
        for (const auto& s : parts) {
          if (!s.ok()) return s;
        }
        break;
      }
      case pong::v1::ScheduledChange::kPaddleHeight: {
        ch.kind = world::ChangeKind::kPaddleHeight;
        const std::string name = fmt::format("changes[{}].paddle_height", i);
        if (p2p::Status s = CopyInt(name.c_str(), true, wire.paddle_height(), ch.paddle_height);
            !s.ok()) {
          return s;
        }
        break;
      }
      case pong::v1::ScheduledChange::CHANGE_NOT_SET:
        return p2p::InvalidArgument(
            fmt::format("world config: changes[{}] sets no change; set second_puck, obstacle or "
                        "paddle_height",
                        i));
    }
    c.changes.push_back(ch);
  }
  return c;
}

pong::v1::WorldConfig ConfigToProto(const world::WorldConfig& c) {
  pong::v1::WorldConfig o;
  o.set_width(static_cast<uint32_t>(c.width));
  o.set_height(static_cast<uint32_t>(c.height));
  o.set_wall_thickness(static_cast<uint32_t>(c.wall_thickness));
  o.set_paddle_width(static_cast<uint32_t>(c.paddle_width));
  o.set_paddle_height(static_cast<uint32_t>(c.paddle_height));
  o.set_paddle_margin(static_cast<uint32_t>(c.paddle_margin));
  o.set_paddle_speed(static_cast<uint32_t>(c.paddle_speed));
  o.set_puck_size(static_cast<uint32_t>(c.puck_size));
  o.set_puck_speed_x(c.puck_speed_x);
  o.set_puck_vy_max(c.puck_vy_max);
  o.set_random_x_direction(c.random_x_direction);
  o.set_english(c.english);
  o.set_centre_band(c.centre_band);
  o.set_pixel_noise(c.pixel_noise);
  o.set_max_steps(static_cast<uint32_t>(c.max_steps));
  for (const world::ScheduledChange& ch : c.changes) {
    pong::v1::ScheduledChange* wire = o.add_changes();
    wire->set_episode(static_cast<uint32_t>(ch.episode));
    switch (ch.kind) {
      case world::ChangeKind::kSecondPuck:
        wire->mutable_second_puck();
        break;
      case world::ChangeKind::kObstacle: {
        pong::v1::Obstacle* b = wire->mutable_obstacle();
        b->set_x(static_cast<uint32_t>(ch.x));
        b->set_y(static_cast<uint32_t>(ch.y));
        b->set_width(static_cast<uint32_t>(ch.width));
        b->set_height(static_cast<uint32_t>(ch.height));
        break;
      }
      case world::ChangeKind::kPaddleHeight:
        wire->set_paddle_height(static_cast<uint32_t>(ch.paddle_height));
        break;
    }
  }
  return o;
}

void EncodeFrame(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding,
                 pong::v1::Frame& wire) {
  wire.set_width(static_cast<uint32_t>(frame.width()));
  wire.set_height(static_cast<uint32_t>(frame.height()));
  wire.set_encoding(encoding);
  std::string* data = wire.mutable_data();
  const auto bytes = frame.bytes();
  if (encoding == pong::v1::FRAME_ENCODING_BYTES) {
    data->resize(frame.pixel_count());
    for (size_t i = 0; i < frame.pixel_count(); ++i) {
      (*data)[i] = static_cast<char>((bytes[i >> 3] >> (7 - (i & 7))) & 1);
    }
  } else if (encoding == pong::v1::FRAME_ENCODING_ROW_RUNS) {
    EncodeRowRuns(frame, *data);
  } else {
    data->assign(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  }
}

void EncodeFrame(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding,
                 RowRunEncoder& row_runs, pong::v1::Frame& wire) {
  if (encoding != pong::v1::FRAME_ENCODING_ROW_RUNS) {
    EncodeFrame(frame, encoding, wire);
    return;
  }
  wire.set_width(static_cast<uint32_t>(frame.width()));
  wire.set_height(static_cast<uint32_t>(frame.height()));
  wire.set_encoding(encoding);
  row_runs.Encode(frame, *wire.mutable_data());
}

void EncodeRowRuns(const p2p::BitFrame& frame, std::string& out) {
  const auto width = static_cast<uint64_t>(frame.width());
  const auto height = static_cast<uint64_t>(frame.height());
  char* scratch = Scratch(MaxEncodedFrameBytes(width, height, pong::v1::FRAME_ENCODING_ROW_RUNS));
  const char* end = EncodeRows(frame, 0, height, scratch, nullptr, nullptr);
  out.assign(scratch, static_cast<size_t>(end - scratch));
}

void RowRunEncoder::Encode(const p2p::BitFrame& frame, std::string& out) {
  EncodeAgainstBase(frame, nullptr);
  out.assign(encoded_);
}

void RowRunEncoder::EncodeDelta(const p2p::BitFrame& frame, std::string& out) {
  P2P_CHECK_MSG(HoldsBase(frame.width(), frame.height()),
                "a ROW_DELTA frame needs a base of its size: Encode a key frame first");
  EncodeAgainstBase(frame, &out);
}

void RowRunEncoder::EncodeAgainstBase(const p2p::BitFrame& frame, std::string* delta) {
  const auto width = static_cast<uint64_t>(frame.width());
  const auto height = static_cast<uint64_t>(frame.height());
  const auto bytes = frame.bytes();
  const uint64_t runs_bytes =
      MaxEncodedFrameBytes(width, height, pong::v1::FRAME_ENCODING_ROW_RUNS);
  // The new encoding goes at the start of the scratch buffer, a delta after it.
  char* scratch = Scratch(
      runs_bytes + (delta == nullptr
                        ? 0
                        : MaxEncodedFrameBytes(width, height, pong::v1::FRAME_ENCODING_ROW_DELTA)));
  if (frame.width() != width_ || frame.height() != height_) {
    width_ = frame.width();
    height_ = frame.height();
    previous_.assign(bytes.begin(), bytes.end());
    row_ends_.assign(height, 0);
    const char* end = EncodeRows(frame, 0, height, scratch, row_ends_.data(), scratch);
    encoded_.assign(scratch, static_cast<size_t>(end - scratch));
    return;
  }
  if (delta != nullptr && old_ends_.size() != height) old_ends_.assign(height, 0);
  char* const delta_begin = scratch + runs_bytes;
  char* delta_at = delta_begin;
  uint64_t delta_row = 0;  // the row after the last one the delta lists
  // The rows that differ from the previous frame (compared 512 pixels at a time, then 64 at a
  // time where they differ) are encoded again; the others' bytes are copied from the previous
  // encoding.
  char* at = scratch;
  uint64_t clean_from = 0;  // the first row not yet written
  uint64_t old_from = 0;    // where that row starts in the previous encoding
  int64_t shift = 0;        // its offset in the new encoding minus that in the previous one
  const auto copy_clean = [&](uint64_t upto) {  // rows [clean_from, upto) as they were
    if (upto == clean_from) return;             // (row_ends_ before clean_from are the new ones)
    const uint64_t old_to = upto == 0 ? 0 : row_ends_[upto - 1];
    std::memcpy(at, encoded_.data() + old_from, old_to - old_from);
    at += old_to - old_from;
    for (uint64_t y = clean_from; y < upto; ++y) {
      row_ends_[y] = static_cast<uint32_t>(static_cast<int64_t>(row_ends_[y]) + shift);
    }
    clean_from = upto;
    old_from = old_to;
  };
  // Lists in the delta the rows of [first, last), just encoded again from `begin` on, whose
  // bytes differ from their previous encoding (old_ends_ and `old_begin`): a row's encoding is
  // canonical, so its bytes differ exactly when its pixels do.
  const auto list_changed = [&](uint64_t first, uint64_t last, const char* begin,
                                uint64_t old_begin) {
    for (uint64_t y = first; y < last; ++y) {
      const char* end = scratch + row_ends_[y];
      const auto size = static_cast<size_t>(end - begin);
      if (size != old_ends_[y] - old_begin ||
          std::memcmp(begin, encoded_.data() + old_begin, size) != 0) {
        delta_at = WriteVarint(y - delta_row, delta_at);
        std::memcpy(delta_at, begin, size);
        delta_at += size;
        delta_row = y + 1;
      }
      begin = end;
      old_begin = old_ends_[y];
    }
  };
  const auto encode = [&](uint64_t first, uint64_t last) {  // rows [first, last) again
    copy_clean(first);
    const uint64_t old_to = row_ends_[last - 1];
    if (delta != nullptr) {
      std::copy(row_ends_.begin() + static_cast<ptrdiff_t>(first),
                row_ends_.begin() + static_cast<ptrdiff_t>(last),
                old_ends_.begin() + static_cast<ptrdiff_t>(first));
    }
    const char* begin = at;
    at = EncodeRows(frame, first, last, at, row_ends_.data(), scratch);
    if (delta != nullptr) list_changed(first, last, begin, old_from);
    shift = static_cast<int64_t>(row_ends_[last - 1]) - static_cast<int64_t>(old_to);
    clean_from = last;
    old_from = old_to;
  };
  const size_t size = bytes.size();
  const std::span<const uint8_t> previous(previous_);
  uint64_t dirty_first = 0;
  uint64_t dirty_last = 0;  // the pending rows to encode again: [dirty_first, dirty_last)
  for (size_t b = 0; b < size; b += 64) {
    const size_t n = std::min<size_t>(64, size - b);
    if (n == 64 && SameBlock(bytes.data() + b, previous_.data() + b)) continue;
    // The rows of the pixels from the first to the last that differ, word by word.
    for (size_t w = b / 8; w < (b + n + 7) / 8; ++w) {
      const uint64_t differ = LoadWord(bytes, w) ^ LoadWord(previous, w);
      if (differ == 0) continue;
      const uint64_t first = std::min<uint64_t>(
          (w * 64 + static_cast<uint64_t>(std::countl_zero(differ))) / width, height - 1);
      const uint64_t last = std::min<uint64_t>(
          (w * 64 + 63 - static_cast<uint64_t>(std::countr_zero(differ))) / width + 1, height);
      if (dirty_last == 0 || first > dirty_last) {
        if (dirty_last != 0) encode(dirty_first, dirty_last);
        dirty_first = first;
      }
      dirty_last = std::max(dirty_last, last);
    }
    std::memcpy(previous_.data() + b, bytes.data() + b, n);
  }
  if (dirty_last != 0) {  // else the same frame as before
    encode(dirty_first, dirty_last);
    copy_clean(height);
    encoded_.assign(scratch, static_cast<size_t>(at - scratch));
  }
  if (delta != nullptr) delta->assign(delta_begin, static_cast<size_t>(delta_at - delta_begin));
}

void EncodeDeltaFrame(const p2p::BitFrame& frame, uint64_t number, bool key,
                      RowRunEncoder& row_runs, pong::v1::Frame& wire) {
  wire.set_width(static_cast<uint32_t>(frame.width()));
  wire.set_height(static_cast<uint32_t>(frame.height()));
  wire.set_number(number);
  if (key || !row_runs.HoldsBase(frame.width(), frame.height())) {
    wire.set_encoding(pong::v1::FRAME_ENCODING_ROW_RUNS);
    row_runs.Encode(frame, *wire.mutable_data());
  } else {
    wire.set_encoding(pong::v1::FRAME_ENCODING_ROW_DELTA);
    row_runs.EncodeDelta(frame, *wire.mutable_data());
  }
}

uint64_t MaxEncodedFrameBytes(uint64_t width, uint64_t height, pong::v1::FrameEncoding encoding) {
  switch (encoding) {
    case pong::v1::FRAME_ENCODING_BYTES:
      return width * height;
    case pong::v1::FRAME_ENCODING_ROW_RUNS:
      return height * (width + 6);
    case pong::v1::FRAME_ENCODING_ROW_DELTA:
      return height * (width + 11);
    default:
      return p2p::PackedSize(static_cast<int>(width), static_cast<int>(height));
  }
}

}  // namespace pong::server
