#include "agent/perception/components.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "common/check.h"

namespace bootstrap::perception {
namespace {

// Loads 8 packed bytes in the machine's byte order.
inline uint64_t LoadRaw(const uint8_t* p) {
  uint64_t w;
  std::memcpy(&w, p, sizeof(w));
  return w;
}

// A raw word as one whose most significant bit is the first pixel.
inline uint64_t MostSignificantFirst(uint64_t raw) {
  if constexpr (std::endian::native == std::endian::little) return __builtin_bswap64(raw);
  return raw;
}

// Loads 8 packed bytes as one word whose most significant bit is the first pixel.
inline uint64_t LoadWord(const uint8_t* p) { return MostSignificantFirst(LoadRaw(p)); }

// The same for the last, partial word: missing bytes read as zero.
inline uint64_t LoadTail(const uint8_t* p, size_t n) {
  uint8_t buf[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::memcpy(buf, p, n);
  return LoadWord(buf);
}

}  // namespace

const std::vector<Component>& ComponentLabeler::Label(p2p::BitFrameView frame,
                                                      p2p::BitFrameView background,
                                                      Connectivity connectivity) {
  P2P_CHECK(frame.width() == background.width() && frame.height() == background.height());
  return LabelImpl(frame, &background, connectivity);
}

const std::vector<Component>& ComponentLabeler::Label(p2p::BitFrameView frame,
                                                      p2p::BitFrameView background,
                                                      Connectivity connectivity, int min_area) {
  Label(frame, background, connectivity);
  std::erase_if(components_, [min_area](const Component& c) { return c.area < min_area; });
  return components_;
}

const std::vector<Component>& ComponentLabeler::Label(p2p::BitFrameView frame,
                                                      Connectivity connectivity) {
  return LabelImpl(frame, nullptr, connectivity);
}

int ComponentLabeler::Find(int i) {
  while (runs_[i].parent != i) {
    runs_[i].parent = runs_[runs_[i].parent].parent;  // path halving
    i = runs_[i].parent;
  }
  return i;
}

void ComponentLabeler::EmitRun(int y, int x0, int x1) {
  if (y != cur_row_) {
    // Runs of the row above are the only candidates for joining.
    if (y == cur_row_ + 1) {
      prev_row_begin_ = cur_row_begin_;
      prev_row_end_ = runs_.size();
    } else {
      prev_row_begin_ = prev_row_end_ = runs_.size();
    }
    prev_cursor_ = prev_row_begin_;
    cur_row_begin_ = runs_.size();
    cur_row_ = y;
  }
  const int self = static_cast<int>(runs_.size());
  runs_.push_back(Run{y, x0, x1, self, 0, -1});
  // Runs above that end left of this one cannot reach it or any later run of this row.
  while (prev_cursor_ < prev_row_end_ && runs_[prev_cursor_].x1 + reach_ < x0) ++prev_cursor_;
  for (size_t q = prev_cursor_; q < prev_row_end_ && runs_[q].x0 <= x1 + reach_; ++q) {
    const int overlap = std::min(x1, runs_[q].x1) - std::max(x0, runs_[q].x0) + 1;
    if (overlap > 0) runs_[self].shared += overlap;
    // Union: the root with the larger index goes under the smaller, so a set's root is its
    // first run in raster order.
    const int a = Find(self);
    const int b = Find(static_cast<int>(q));
    if (a != b) runs_[std::max(a, b)].parent = std::min(a, b);
  }
}

void ComponentLabeler::FlushLinearRun(size_t start, size_t end) {
  // [start, end] are pixel indices of consecutive on-bits; split them at row ends.
  end = std::min(end, pixel_count_ - 1);
  const size_t width = static_cast<size_t>(width_);
  while (start <= end) {
    if (start >= row_start_ + width) {
      // Active pixels are sparse: jump over the empty rows at once.
      row_ = static_cast<int>(start / width);
      row_start_ = static_cast<size_t>(row_) * width;
    }
    const size_t seg_end = std::min(end, row_start_ + width - 1);
    EmitRun(row_, static_cast<int>(start - row_start_), static_cast<int>(seg_end - row_start_));
    start = seg_end + 1;
  }
}

const std::vector<Component>& ComponentLabeler::LabelImpl(p2p::BitFrameView frame,
                                                          const p2p::BitFrameView* background,
                                                          Connectivity connectivity) {
  runs_.clear();
  components_.clear();
  width_ = frame.width();
  pixel_count_ = frame.pixel_count();
  reach_ = connectivity == Connectivity::kEight ? 1 : 0;
  row_ = 0;
  row_start_ = 0;
  cur_row_ = -2;
  cur_row_begin_ = prev_row_begin_ = prev_row_end_ = prev_cursor_ = 0;
  active_pixels_ = 0;

  const std::span<const uint8_t> fb = frame.bytes();
  const uint8_t* f = fb.data();
  const uint8_t* b = background != nullptr ? background->bytes().data() : nullptr;
  const size_t n_bytes = fb.size();
  const size_t full_words = n_bytes / 8;

  bool open = false;
  size_t open_start = 0;
  size_t open_end = 0;
  auto scan_word = [&](uint64_t v, size_t base) {
    while (v != 0) {
      const int lz = std::countl_zero(v);
      const int ones = std::countl_one(v << lz);
      const size_t start = base + static_cast<size_t>(lz);
      const size_t end = start + static_cast<size_t>(ones) - 1;
      if (open && start == open_end + 1) {
        open_end = end;
      } else {
        if (open) FlushLinearRun(open_start, open_end);
        open = true;
        open_start = start;
        open_end = end;
      }
      const int used = lz + ones;
      v = used >= 64 ? 0 : v & (~uint64_t{0} >> used);
    }
  };
  // Active pixels are sparse: most blocks of four words differ from the background nowhere,
  // which one test of the raw words finds (byte order matters only inside a nonzero word).
  const auto raw_diff = [f, b](size_t word) {
    const uint64_t v = LoadRaw(f + 8 * word);
    return b != nullptr ? v ^ LoadRaw(b + 8 * word) : v;
  };
  size_t w = 0;
  for (; w + 4 <= full_words; w += 4) {
    const uint64_t block[4] = {raw_diff(w), raw_diff(w + 1), raw_diff(w + 2), raw_diff(w + 3)};
    if ((block[0] | block[1] | block[2] | block[3]) == 0) continue;
    for (size_t k = 0; k < 4; ++k) {
      if (block[k] != 0) scan_word(MostSignificantFirst(block[k]), 64 * (w + k));
    }
  }
  for (; w < full_words; ++w) {
    uint64_t v = LoadWord(f + 8 * w);
    if (b != nullptr) v ^= LoadWord(b + 8 * w);
    if (v != 0) scan_word(v, 64 * w);
  }
  if (const size_t tail = n_bytes - 8 * full_words; tail > 0) {
    uint64_t v = LoadTail(f + 8 * full_words, tail);
    if (b != nullptr) v ^= LoadTail(b + 8 * full_words, tail);
    // Padding bits past the last pixel are not pixels.
    const size_t valid = pixel_count_ - 64 * full_words;
    if (valid < 64) v &= ~(~uint64_t{0} >> valid);
    if (v != 0) scan_word(v, 64 * full_words);
  }
  if (open) FlushLinearRun(open_start, open_end);

  // Final pass in raster order: roots come first, so components are numbered by first pixel.
  sums_.clear();
  for (size_t i = 0; i < runs_.size(); ++i) {
    Run& r = runs_[i];
    const int root = Find(static_cast<int>(i));
    if (root == static_cast<int>(i)) {
      r.component = static_cast<int>(components_.size());
      Component c;
      c.box = BoundingBox{r.x0, r.y, 0, 1};
      c.box.width = r.x1 - r.x0 + 1;
      components_.push_back(c);
      sums_.emplace_back();
    } else {
      r.component = runs_[root].component;
    }
    Component& c = components_[r.component];
    const int len = r.x1 - r.x0 + 1;
    c.area += len;
    c.perimeter += 2 * len + 2 - 2 * r.shared;
    sums_[r.component].x2 += static_cast<int64_t>(len) * (r.x0 + r.x1);
    sums_[r.component].y += static_cast<int64_t>(len) * r.y;
    const int left = std::min(c.box.left, r.x0);
    const int right = std::max(c.box.right(), r.x1);
    const int bottom = std::max(c.box.bottom(), r.y);
    c.box.left = left;
    c.box.width = right - left + 1;
    c.box.height = bottom - c.box.top + 1;
    active_pixels_ += len;
  }
  for (size_t k = 0; k < components_.size(); ++k) {
    Component& c = components_[k];
    c.centroid_x = static_cast<double>(sums_[k].x2) / (2.0 * c.area);
    c.centroid_y = static_cast<double>(sums_[k].y) / c.area;
  }
  return components_;
}

}  // namespace bootstrap::perception
