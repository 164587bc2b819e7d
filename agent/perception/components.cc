#include "agent/perception/components.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "pong/common/check.h"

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

// Two words, XORed and ORed 16 bytes at a time (one SSE2 register on x86-64).
using Bytes16 = uint64_t __attribute__((vector_size(16)));

inline Bytes16 Load16(const uint8_t* p) {
  Bytes16 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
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
  RunLabel* labels = labels_.data();
  while (labels[i].parent != i) {
    labels[i].parent = labels[labels[i].parent].parent;  // path halving
    i = labels[i].parent;
  }
  return i;
}

template <bool kSubtract>
void ComponentLabeler::Scan(const uint8_t* f, const uint8_t* b, size_t n_bytes) {
  // The whole scan keeps its state in locals (registers), not in members that every store
  // to a label might alias: the labels too, in a raw array grown by doubling.
  const size_t width = static_cast<size_t>(width_);
  const size_t pixel_count = pixel_count_;
  const int reach = reach_;
  // A row holds at most (width + 1) / 2 runs: the two row buffers never grow mid-scan.
  const size_t max_row_runs = width / 2 + 1;
  if (above_.size() < max_row_runs) above_.resize(max_row_runs);
  if (row_runs_.size() < max_row_runs) row_runs_.resize(max_row_runs);
  if (labels_.empty()) labels_.resize(64);
  RunLabel* labels = labels_.data();
  int n_labels = 0;
  Run* above = above_.data();   // runs of the row above cur_row (none if it had none)
  Run* cur = row_runs_.data();  // runs of cur_row so far
  size_t n_above = 0;
  size_t n_cur = 0;
  size_t cursor = 0;  // first run above that may still touch a run of cur_row
  int cur_row = -2;

  const auto find = [&](int i) __attribute__((always_inline)) {
    while (labels[i].parent != i) {
      labels[i].parent = labels[labels[i].parent].parent;  // path halving
      i = labels[i].parent;
    }
    return i;
  };

  // Adds to their labels the deferred rows of the strips that end with `runs` (of row `y`):
  // rows y - extra + 1 to y of each, every one a copy of the run shifted down, sharing all
  // its columns with the row above (hence 2 perimeter edges a row).
  const auto settle = [&](const Run* runs, size_t n, int y) __attribute__((always_inline)) {
    for (size_t i = 0; i < n; ++i) {
      const int e = runs[i].extra;
      if (e <= 0) continue;
      const int len = runs[i].x1 - runs[i].x0 + 1;
      RunLabel& l = labels[runs[i].label];
      l.area += len * e;
      l.perimeter += 2 * e;
      l.bottom = std::max(l.bottom, y);
      l.x2 += static_cast<int64_t>(len) * (runs[i].x0 + runs[i].x1) * e;
      l.y += static_cast<int64_t>(len) * e * (2 * y - e + 1) / 2;
    }
  };

  // Labels one run from the runs it touches in the row above and adds it to its label's sums.
  const auto emit = [&](int y, int x0, int x1) __attribute__((always_inline)) {
    if (y != cur_row) {
      // The strips of the row above cur_row that did not go on into it end.
      settle(above, n_above, cur_row - 1);
      // Runs of the row above are the only candidates for joining.
      if (y == cur_row + 1) {
        std::swap(above, cur);
        n_above = n_cur;
      } else {
        settle(cur, n_cur, cur_row);
        n_above = 0;
      }
      n_cur = 0;
      cursor = 0;
      cur_row = y;
    }
    // Runs above that end left of this one cannot reach it or any later run of this row.
    while (cursor < n_above && above[cursor].x1 + reach < x0) ++cursor;
    const int len = x1 - x0 + 1;
    size_t q = cursor;
    if (q < n_above && above[q].x0 == x0 && above[q].x1 == x1 &&
        (q + 1 == n_above || above[q + 1].x0 > x1 + reach)) {
      // The same columns as the only run it touches above: that run's strip goes on.
      cur[n_cur++] = Run{x0, x1, above[q].label, std::max(above[q].extra, 0) + 1};
      above[q].extra = -1;
      return;
    }
    if (q == n_above || above[q].x0 > x1 + reach) {
      // Touches nothing above: a new label, its sums this run's.
      if (n_labels == static_cast<int>(labels_.size())) {
        labels_.resize(2 * labels_.size());
        labels = labels_.data();
      }
      const int label = n_labels++;
      labels[label] = RunLabel{label,
                               len,
                               2 * len + 2,
                               x0,
                               x1,
                               y,
                               y,
                               static_cast<int64_t>(len) * (x0 + x1),
                               static_cast<int64_t>(len) * y};
      cur[n_cur++] = Run{x0, x1, label, 0};
      return;
    }
    int label = find(above[q].label);
    int shared = std::max(0, std::min(x1, above[q].x1) - std::max(x0, above[q].x0) + 1);
    for (++q; q < n_above && above[q].x0 <= x1 + reach; ++q) {
      shared += std::max(0, std::min(x1, above[q].x1) - std::max(x0, above[q].x0) + 1);
      const int other = find(above[q].label);
      if (other != label) {
        // The root with the larger index goes under the smaller (see RunLabel).
        labels[std::max(label, other)].parent = std::min(label, other);
        label = std::min(label, other);
      }
    }
    cur[n_cur++] = Run{x0, x1, label, 0};
    RunLabel& l = labels[label];
    l.area += len;
    l.perimeter += 2 * len + 2 - 2 * shared;
    l.left = std::min(l.left, x0);
    l.right = std::max(l.right, x1);
    l.bottom = y;
    l.x2 += static_cast<int64_t>(len) * (x0 + x1);
    l.y += static_cast<int64_t>(len) * y;
  };

  // Splits the consecutive active bits [start, end] (pixel indices) at row ends. `row` is the
  // row of the last run flushed, starting at pixel row_start and ending before next_row.
  int row = 0;
  size_t row_start = 0;
  size_t next_row = width;
  const auto flush = [&](size_t start, size_t end) __attribute__((always_inline)) {
    for (;;) {
      if (start >= next_row) {
        if (start < next_row + width) {
          ++row;  // the next row: no division
          row_start = next_row;
        } else {
          // Active pixels are sparse: jump over the empty rows at once.
          row = static_cast<int>(start / width);
          row_start = static_cast<size_t>(row) * width;
        }
        next_row = row_start + width;
      }
      if (end < next_row) {
        emit(row, static_cast<int>(start - row_start), static_cast<int>(end - row_start));
        return;
      }
      emit(row, static_cast<int>(start - row_start), static_cast<int>(width - 1));
      start = next_row;
    }
  };

  // The linear run of consecutive active bits being extended across words: [open_start,
  // open_end), empty while open_end is 0 (a run ends past bit 0).
  size_t open_start = 0;
  size_t open_end = 0;
  const auto scan_word = [&](uint64_t v, size_t base) __attribute__((always_inline)) {
    while (v != 0) {
      const int lz = std::countl_zero(v);
      const int ones = std::countl_one(v << lz);
      const size_t start = base + static_cast<size_t>(lz);
      const size_t end = start + static_cast<size_t>(ones);
      if (start != open_end) {
        if (open_end != 0) flush(open_start, open_end - 1);
        open_start = start;
      }
      open_end = end;
      const int used = lz + ones;
      v = used >= 64 ? 0 : v & (~uint64_t{0} >> used);
    }
  };

  // Words wholly of pixels; the rest, up to 8 bytes, is the tail, its padding bits masked.
  const size_t full_words = pixel_count / 64;
  // Active pixels are sparse: most blocks of eight words differ from the background nowhere,
  // which one test of their OR finds, 16 bytes at a time (byte order matters only inside a
  // nonzero word); a block that differs is scanned from the same registers.
  size_t w = 0;
  for (; w + 8 <= full_words; w += 8) {
    Bytes16 v[4];
    for (size_t k = 0; k < 4; ++k) {
      v[k] = Load16(f + 8 * w + 16 * k);
      if constexpr (kSubtract) v[k] ^= Load16(b + 8 * w + 16 * k);
    }
    const Bytes16 any = (v[0] | v[1]) | (v[2] | v[3]);
    if ((any[0] | any[1]) == 0) continue;
    for (size_t k = 0; k < 8; ++k) {
      if (const uint64_t d = v[k / 2][k % 2]; d != 0) {
        scan_word(MostSignificantFirst(d), 64 * (w + k));
      }
    }
  }
  for (; w < full_words; ++w) {
    uint64_t d = LoadRaw(f + 8 * w);
    if constexpr (kSubtract) d ^= LoadRaw(b + 8 * w);
    if (d != 0) scan_word(MostSignificantFirst(d), 64 * w);
  }
  if (const size_t tail = n_bytes - 8 * full_words; tail > 0) {
    uint64_t d = LoadTail(f + 8 * full_words, tail);
    if constexpr (kSubtract) d ^= LoadTail(b + 8 * full_words, tail);
    // Padding bits past the last pixel are not pixels.
    d &= ~(~uint64_t{0} >> (pixel_count - 64 * full_words));
    if (d != 0) scan_word(d, 64 * full_words);
  }
  if (open_end != 0) flush(open_start, open_end - 1);
  settle(above, n_above, cur_row - 1);
  settle(cur, n_cur, cur_row);
  n_labels_ = n_labels;
}

void ComponentLabeler::Collect() {
  // Labels in index order: a label's root comes before it, so its sums are added to a root
  // that is final, and the roots, in order, are the components in raster order.
  const auto n_labels = static_cast<size_t>(n_labels_);
  for (size_t i = 0; i < n_labels; ++i) {
    const int root = Find(static_cast<int>(i));
    if (root == static_cast<int>(i)) continue;
    const RunLabel& l = labels_[i];
    RunLabel& r = labels_[root];
    r.area += l.area;
    r.perimeter += l.perimeter;
    r.left = std::min(r.left, l.left);
    r.right = std::max(r.right, l.right);
    r.bottom = std::max(r.bottom, l.bottom);
    r.x2 += l.x2;
    r.y += l.y;
  }
  for (size_t i = 0; i < n_labels; ++i) {
    const RunLabel& l = labels_[i];
    if (l.parent != static_cast<int>(i)) continue;
    Component c;
    c.area = l.area;
    c.perimeter = l.perimeter;
    c.box = BoundingBox{l.left, l.top, l.right - l.left + 1, l.bottom - l.top + 1};
    c.centroid_x = static_cast<double>(l.x2) / (2.0 * l.area);
    c.centroid_y = static_cast<double>(l.y) / l.area;
    components_.push_back(c);
    active_pixels_ += l.area;
  }
}

const std::vector<Component>& ComponentLabeler::LabelImpl(p2p::BitFrameView frame,
                                                          const p2p::BitFrameView* background,
                                                          Connectivity connectivity) {
  n_labels_ = 0;
  components_.clear();
  width_ = frame.width();
  pixel_count_ = frame.pixel_count();
  reach_ = connectivity == Connectivity::kEight ? 1 : 0;
  active_pixels_ = 0;

  const std::span<const uint8_t> fb = frame.bytes();
  if (background != nullptr) {
    Scan<true>(fb.data(), background->bytes().data(), fb.size());
  } else {
    Scan<false>(fb.data(), nullptr, fb.size());
  }
  Collect();
  return components_;
}

}  // namespace bootstrap::perception
