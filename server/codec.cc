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
// row_ends[y], as an offset from `origin`. With `row_skips`, each row after the first is
// preceded by a ROW_DELTA skip of 0 (the rows are listed one after the other).
class RowRunWriter {
 public:
  RowRunWriter(uint64_t width, uint64_t first_row, uint64_t last_row, char* buffer,
               uint32_t* row_ends, const char* origin, bool row_skips)
      : width_(width),
        last_row_(last_row),
        out_(buffer),
        row_(first_row),
        row_begin_(first_row * width),
        row_ends_(row_ends),
        origin_(origin),
        row_skips_(row_skips) {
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
    if (row_skips_) *out_++ = 0;
    OpenRow();
  }

  uint64_t width_;
  uint64_t last_row_;
  char* out_;
  uint64_t row_;
  uint64_t row_begin_;         // bit index of the current row's first pixel
  uint32_t* row_ends_;         // where each row's end is noted (nullptr: nowhere)
  const char* origin_;         // what row_ends_ are offsets from
  bool row_skips_;             // a skip of 0 before each row after the first
  uint64_t previous_end_ = 0;  // bit index where the row's previous run ended
  uint64_t runs_ = 0;          // in the current row so far
  char* count_at_ = nullptr;   // where the current row's run count is written
};

// 16 bytes as two 64-bit lanes, which GCC and Clang compile to one SSE2 (or NEON) register: the
// scalar loops over 8-byte words are not vectorized, and a frame's comparison is most of the cost
// of encoding what changed.
using Lanes = uint64_t __attribute__((vector_size(16)));

Lanes Load16(const uint8_t* p) {
  Lanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// Whether the 64 bytes at `p` are all 0.
bool AllOff(const uint8_t* p) {
  const Lanes any = Load16(p) | Load16(p + 16) | Load16(p + 32) | Load16(p + 48);
  return (any[0] | any[1]) == 0;
}

// Whether the 64 bytes at `a` and `b` are the same.
bool SameBlock(const uint8_t* a, const uint8_t* b) {
  const Lanes any = (Load16(a) ^ Load16(b)) | (Load16(a + 16) ^ Load16(b + 16)) |
                    (Load16(a + 32) ^ Load16(b + 32)) | (Load16(a + 48) ^ Load16(b + 48));
  return (any[0] | any[1]) == 0;
}

// The offset of the first 64-byte block in [from, limit) (`from` a multiple of 64, `limit` too or
// the frames' size) where the packed frames `a` and `b` differ, or of their last, partial block;
// `limit` when there is none. Skips 256 equal bytes at a time: most of a frame is as it was.
size_t NextDifferingBlock(const uint8_t* a, const uint8_t* b, size_t from, size_t limit) {
  while (from + 256 <= limit) {
    Lanes any = Load16(a + from) ^ Load16(b + from);
    for (size_t i = 16; i < 256; i += 16) any |= Load16(a + from + i) ^ Load16(b + from + i);
    if ((any[0] | any[1]) != 0) break;
    from += 256;
  }
  while (from + 64 <= limit && SameBlock(a + from, b + from)) from += 64;
  return from;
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
// returns its end (row_ends, origin and row_skips as for RowRunWriter). Scans the packed frame
// 64 bits at a time and skips all-off (or, inside a run, all-on) words, so the cost follows the
// number of runs, not of pixels.
char* EncodeRows(const p2p::BitFrame& frame, uint64_t first_row, uint64_t last_row, char* out,
                 uint32_t* row_ends, const char* origin, bool row_skips = false) {
  const auto bytes = frame.bytes();
  const auto width = static_cast<uint64_t>(frame.width());
  const uint64_t begin = first_row * width;
  const uint64_t end = last_row * width;
  RowRunWriter writer(width, first_row, last_row, out, row_ends, origin, row_skips);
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

// Whether the 8 bytes of word `word` are the same in `a` and `b` (of one size); false for a last,
// partial word, which LoadWord compares.
bool SameWord(std::span<const uint8_t> a, std::span<const uint8_t> b, size_t word) {
  const size_t at = word * 8;
  if (at + 8 > a.size()) return false;
  uint64_t x = 0;
  uint64_t y = 0;
  std::memcpy(&x, a.data() + at, 8);
  std::memcpy(&y, b.data() + at, 8);
  return x == y;
}

// Whether row `y` of width `width` differs between the packed frames `a` and `b` (of one size).
bool RowDiffers(std::span<const uint8_t> a, std::span<const uint8_t> b, uint64_t y,
                uint64_t width) {
  const uint64_t begin = y * width;
  const uint64_t end = begin + width;
  for (uint64_t w = begin / 64; w * 64 < end; ++w) {
    uint64_t differ = LoadWord(a, w) ^ LoadWord(b, w);
    const uint64_t base = w * 64;
    if (base < begin) differ &= ~uint64_t{0} >> (begin - base);
    if (base + 64 > end) differ &= ~(~uint64_t{0} >> (end - base));
    if (differ != 0) return true;
  }
  return false;
}

// The rows of a width x height frame outside which two frames are known to be equal.
using RowList = std::span<const world::World::RowRange>;

// Finds where the packed frames `bytes` and `previous` (of one size, width x height) differ,
// within the rows `rows` (in increasing order and apart; outside them the frames are equal),
// comparing 2048 pixels at a time, then 512, then 64 where they differ: calls on_rows(first,
// last) for each range of rows [first, last) that holds differing pixels (the rows of a 64-bit
// word's first and last differing pixels, two at most, merged with the next word's where they
// touch), once the words past the range are compared; and on_block(b, n) after the n bytes of
// each differing 64-byte block from offset b on are compared. The calls are the same for any
// `rows` that holds every differing pixel: only 64-byte blocks that are equal are left out.
template <typename OnRows, typename OnBlock>
void ForEachDifferingRows(std::span<const uint8_t> bytes, std::span<const uint8_t> previous,
                          uint64_t width, uint64_t height, RowList rows, OnRows on_rows,
                          OnBlock on_block) {
  const size_t size = bytes.size();
  uint64_t dirty_first = 0;
  uint64_t dirty_last = 0;  // the pending range: [dirty_first, dirty_last)
  // Each range of rows as the 64-byte blocks that hold it, merged with the next range's where
  // they meet, so that every block is compared once, in order.
  const auto block_of_row = [width](int row) {
    return static_cast<size_t>(static_cast<uint64_t>(row) * width / 8) & ~size_t{63};
  };
  for (size_t r = 0; r < rows.size();) {
    const size_t lo = block_of_row(rows[r].first);
    size_t hi = lo;
    for (; r < rows.size() && block_of_row(rows[r].first) <= hi; ++r) {
      const uint64_t end = (static_cast<uint64_t>(rows[r].last) * width + 7) / 8;
      hi = std::min<size_t>(size, static_cast<size_t>((end + 63) & ~uint64_t{63}));
    }
    for (size_t b = NextDifferingBlock(bytes.data(), previous.data(), lo, hi); b < hi;
         b = NextDifferingBlock(bytes.data(), previous.data(), b + 64, hi)) {
      const size_t n = std::min<size_t>(64, size - b);
      for (size_t w = b / 8; w < (b + n + 7) / 8; ++w) {
        if (SameWord(bytes, previous, w)) continue;  // most words of a block that differs
        const uint64_t differ = LoadWord(bytes, w) ^ LoadWord(previous, w);
        if (differ == 0) continue;
        const uint64_t first = std::min<uint64_t>(
            (w * 64 + static_cast<uint64_t>(std::countl_zero(differ))) / width, height - 1);
        const uint64_t last = std::min<uint64_t>(
            (w * 64 + 63 - static_cast<uint64_t>(std::countr_zero(differ))) / width + 1, height);
        if (dirty_last == 0 || first > dirty_last) {
          if (dirty_last != 0) on_rows(dirty_first, dirty_last);
          dirty_first = first;
        }
        dirty_last = std::max(dirty_last, last);
      }
      on_block(b, n);
    }
  }
  if (dirty_last != 0) on_rows(dirty_first, dirty_last);
}

// Sets `wire`'s size, encoding and number (0: a frame of a world that is not ROW_DELTA, whose
// reused message may have held one that was).
void SetHeader(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding, uint64_t number,
               pong::v1::Frame& wire) {
  wire.set_width(static_cast<uint32_t>(frame.width()));
  wire.set_height(static_cast<uint32_t>(frame.height()));
  wire.set_encoding(encoding);
  wire.set_number(number);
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
  SetHeader(frame, encoding, 0, wire);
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
                 RowRunEncoder& row_runs, pong::v1::Frame& wire, const FrameChanges& changes) {
  if (encoding != pong::v1::FRAME_ENCODING_ROW_RUNS) {
    EncodeFrame(frame, encoding, wire);
    return;
  }
  SetHeader(frame, encoding, 0, wire);
  row_runs.Encode(frame, *wire.mutable_data(), changes);
}

void EncodeRowRuns(const p2p::BitFrame& frame, std::string& out) {
  const auto width = static_cast<uint64_t>(frame.width());
  const auto height = static_cast<uint64_t>(frame.height());
  char* scratch = Scratch(MaxEncodedFrameBytes(width, height, pong::v1::FRAME_ENCODING_ROW_RUNS));
  const char* end = EncodeRows(frame, 0, height, scratch, nullptr, nullptr);
  out.assign(scratch, static_cast<size_t>(end - scratch));
}

bool RowRunEncoder::Follows(const FrameChanges& changes) {
  const bool follows = base_number_ != 0 && changes.number == base_number_ + 1;
  base_number_ = changes.number;
  return follows;
}

void RowRunEncoder::Encode(const p2p::BitFrame& frame, std::string& out,
                           const FrameChanges& changes) {
  const auto width = static_cast<uint64_t>(frame.width());
  const auto height = static_cast<uint64_t>(frame.height());
  const auto bytes = frame.bytes();
  char* scratch = Scratch(MaxEncodedFrameBytes(width, height, pong::v1::FRAME_ENCODING_ROW_RUNS));
  const world::World::RowRange all_rows{0, frame.height()};
  const RowList rows = Follows(changes) ? changes.redrawn.rows() : RowList(&all_rows, 1);
  if (!HoldsBase(frame.width(), frame.height()) || !encoded_current_) {
    base_.Assign(frame);
    row_ends_.resize(height);
    const char* end = EncodeRows(frame, 0, height, scratch, row_ends_.data(), scratch);
    encoded_.assign(scratch, static_cast<size_t>(end - scratch));
    encoded_current_ = true;
    changed_.reserve((bytes.size() + 63) / 64);  // so that EncodeDelta allocates nothing
    out.assign(encoded_);
    return;
  }
  // The rows that differ from the previous frame (compared 2048 pixels at a time, then 512,
  // then 64 where they differ) are encoded again; the others' bytes are copied from the previous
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
  const auto encode = [&](uint64_t first, uint64_t last) {  // rows [first, last) again
    copy_clean(first);
    const uint64_t old_to = row_ends_[last - 1];
    at = EncodeRows(frame, first, last, at, row_ends_.data(), scratch);
    shift = static_cast<int64_t>(row_ends_[last - 1]) - static_cast<int64_t>(old_to);
    clean_from = last;
    old_from = old_to;
  };
  const std::span<uint8_t> previous = base_.mutable_bytes();
  bool changed = false;
  ForEachDifferingRows(
      bytes, previous, width, height, rows,
      [&](uint64_t first, uint64_t last) {
        encode(first, last);
        changed = true;
      },
      // The encoding reads only the new frame, so a block compared is copied into the base.
      [&](size_t b, size_t n) { std::memcpy(previous.data() + b, bytes.data() + b, n); });
  if (!changed) {  // the same frame as before
    out.assign(encoded_);
    return;
  }
  copy_clean(height);
  encoded_.assign(scratch, static_cast<size_t>(at - scratch));
  out.assign(encoded_);
}

void RowRunEncoder::EncodeDelta(const p2p::BitFrame& frame, std::string& out,
                                const FrameChanges& changes) {
  P2P_CHECK_MSG(HoldsBase(frame.width(), frame.height()),
                "a ROW_DELTA frame needs a base of its size: Encode a key frame first");
  const world::World::RowRange all_rows{0, frame.height()};
  const RowList rows = Follows(changes) ? changes.redrawn.rows() : RowList(&all_rows, 1);
  // The base's ROW_RUNS encoding is not kept up to date: the next key frame is encoded whole.
  encoded_current_ = false;
  const auto width = static_cast<uint64_t>(frame.width());
  const auto height = static_cast<uint64_t>(frame.height());
  const auto bytes = frame.bytes();
  char* const begin =
      Scratch(MaxEncodedFrameBytes(width, height, pong::v1::FRAME_ENCODING_ROW_DELTA));
  char* at = begin;
  const std::span<uint8_t> previous = base_.mutable_bytes();
  uint64_t listed_to = 0;  // the row after the last one listed
  // Lists the rows of [first, last) that differ. 64 pixels or more a row, every row of a range
  // holds a pixel that differs (a range is the rows of a 64-bit word's first and last differing
  // pixels, two rows at most, or ranges that touch), so they are encoded at once; narrower
  // rows are compared one by one, the base being still untouched.
  const auto list = [&](uint64_t first, uint64_t last) {
    if (width >= 64) {
      at = WriteVarint(first - listed_to, at);
      at = EncodeRows(frame, first, last, at, nullptr, nullptr, /*row_skips=*/true);
      listed_to = last;
      return;
    }
    for (uint64_t y = first; y < last; ++y) {
      if (!RowDiffers(bytes, previous, y, width)) continue;
      at = WriteVarint(y - listed_to, at);
      at = EncodeRows(frame, y, y + 1, at, nullptr, nullptr);
      listed_to = y + 1;
    }
  };
  // The rows that differ (compared 2048 pixels at a time, then 512, then 64 where they differ),
  // listed once the blocks past them are compared; the blocks that differ are copied into the
  // base at the end.
  changed_.clear();
  ForEachDifferingRows(bytes, previous, width, height, rows, list,
                       [&](size_t b, size_t) { changed_.push_back(static_cast<uint32_t>(b)); });
  const size_t size = bytes.size();
  for (const uint32_t b : changed_) {
    std::memcpy(previous.data() + b, bytes.data() + b, std::min<size_t>(64, size - b));
  }
  out.assign(begin, static_cast<size_t>(at - begin));
}

void EncodeDeltaFrame(const p2p::BitFrame& frame, uint64_t number, bool key,
                      RowRunEncoder& row_runs, pong::v1::Frame& wire, const FrameChanges& changes) {
  if (key || !row_runs.HoldsBase(frame.width(), frame.height())) {
    SetHeader(frame, pong::v1::FRAME_ENCODING_ROW_RUNS, number, wire);
    row_runs.Encode(frame, *wire.mutable_data(), changes);
  } else {
    SetHeader(frame, pong::v1::FRAME_ENCODING_ROW_DELTA, number, wire);
    row_runs.EncodeDelta(frame, *wire.mutable_data(), changes);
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
