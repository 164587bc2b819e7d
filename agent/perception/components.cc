#include "agent/perception/components.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "agent/perception/clear_blocks.h"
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

// Loads 8 packed bytes as one word whose most significant bit is the first pixel.
inline uint64_t LoadWord(const uint8_t* p) { return MostSignificantFirst(LoadRaw(p)); }

// The same for the last, partial word: missing bytes read as zero.
inline uint64_t LoadTail(const uint8_t* p, size_t n) {
  uint8_t buf[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::memcpy(buf, p, n);
  return LoadWord(buf);
}

// What loading a row found: any active pixel, any pixel unlike the row before's.
struct RowLoad {
  bool any;
  bool changed;
};

// Loads a row's active pixels into `now`: row_words words, the row's first pixel the most
// significant bit of the first, from the kShift-th pixel of the bytes at f (XOR b); the
// padding past the row's end cleared by last_mask. Reads row_words + 1 words at f and b.
template <bool kSubtract, int kShift>
__attribute__((always_inline)) inline RowLoad LoadRow(const uint8_t* f, const uint8_t* b,
                                                      size_t row_words, uint64_t last_mask,
                                                      uint64_t* now, const uint64_t* before) {
  const auto word = [&](size_t k) __attribute__((always_inline)) {
    uint64_t d = LoadRaw(f + 8 * k);
    if constexpr (kSubtract) d ^= LoadRaw(b + 8 * k);
    return MostSignificantFirst(d);
  };
  const auto aligned = [](uint64_t here, uint64_t next) __attribute__((always_inline)) {
    if constexpr (kShift == 0) {
      return here;
    } else {
      return (here << kShift) | (next >> (64 - kShift));
    }
  };
  uint64_t set = 0;
  uint64_t diff = 0;
  uint64_t next = word(0);
  const size_t last = row_words - 1;
  for (size_t k = 0; k < last; ++k) {
    const uint64_t here = next;
    next = word(k + 1);
    const uint64_t v = aligned(here, next);
    now[k] = v;
    set |= v;
    diff |= v ^ before[k];
  }
  const uint64_t v = aligned(next, word(last + 1)) & last_mask;
  now[last] = v;
  return RowLoad{(set | v) != 0, (diff | (v ^ before[last])) != 0};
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
  const size_t height = pixel_count / width;
  const int reach = reach_;
  // A row holds at most (width + 1) / 2 runs: the two row buffers never grow mid-scan.
  const size_t max_row_runs = width / 2 + 1;
  if (above_.size() < max_row_runs) above_.resize(max_row_runs);
  if (row_runs_.size() < max_row_runs) row_runs_.resize(max_row_runs);
  if (labels_.empty()) labels_.resize(64);
  // A row's active pixels as row_words words, the first pixel the most significant bit of
  // the first; the row before it in the other half of the buffer. Rows near the end of the
  // frame are read from copies padded with zeros (pad_f_, pad_b_), so no load goes past it.
  const size_t row_words = (width + 63) / 64;
  const size_t row_bytes = 8 * row_words + 8;  // what one row's loads read
  if (row_bits_.size() < 2 * row_words) row_bits_.resize(2 * row_words);
  if (pad_f_.size() < row_bytes) {
    pad_f_.resize(row_bytes);
    pad_b_.resize(row_bytes);
  }
  uint64_t* row_now = row_bits_.data();
  uint64_t* row_before = row_bits_.data() + row_words;
  const int last_bits = static_cast<int>(width - 64 * (row_words - 1));  // 1 to 64
  const uint64_t last_mask = ~uint64_t{0} << (64 - last_bits);
  RunLabel* labels = labels_.data();
  int n_labels = 0;
  Run* above = above_.data();   // runs of the row above cur_row (none if it had none)
  Run* cur = row_runs_.data();  // runs of cur_row so far
  size_t n_above = 0;
  size_t n_cur = 0;
  size_t cursor = 0;  // first run above that may still touch a run of cur_row
  int cur_row = -2;
  int repeats = 0;  // rows after cur_row's last emitted run that repeated it, not yet counted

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

  // Adds the rows that repeated cur_row's runs to their strips (see repeat_row).
  const auto count_repeats = [&]() __attribute__((always_inline)) {
    if (repeats == 0) return;
    for (size_t i = 0; i < n_cur; ++i) cur[i].extra = std::max(cur[i].extra, 0) + repeats;
    repeats = 0;
  };

  // Starts row y, which has active pixels: the strips of the row above cur_row that did not
  // go on into it end, and the runs of cur_row become the row above if y follows it.
  const auto begin_row = [&](int y) __attribute__((always_inline)) {
    count_repeats();
    settle(above, n_above, cur_row - 1);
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
  };

  // Row y holds the same active pixels as the row above, cur_row: each of its runs has the
  // columns of one run above and touches no other, so every strip goes on one row (what
  // emit would do run by run). The runs stay; the rows are counted once the repeats end.
  const auto repeat_row = [&](int y) __attribute__((always_inline)) {
    settle(above, n_above, cur_row - 1);
    n_above = 0;
    ++repeats;
    cur_row = y;
  };

  // Labels one run of cur_row from the runs it touches in the row above and adds it to its
  // label's sums.
  const auto emit = [&](int y, int x0, int x1) __attribute__((always_inline)) {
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

  // Loads row y's active pixels into row_now; returns whether it has any and whether they
  // differ from row_before's.
  const auto load_row = [&](size_t y, bool& any, bool& changed) __attribute__((always_inline)) {
    const size_t bit0 = y * width;
    const size_t byte0 = bit0 / 8;
    const int shift = static_cast<int>(bit0 % 8);  // the row's first pixel in its byte
    const uint8_t* pf = f + byte0;
    const uint8_t* pb = kSubtract ? b + byte0 : nullptr;
    if (byte0 + row_bytes > n_bytes) {
      // The last rows: their loads would pass the frame's end.
      std::memset(pad_f_.data(), 0, row_bytes);
      std::memcpy(pad_f_.data(), pf, n_bytes - byte0);
      pf = pad_f_.data();
      if constexpr (kSubtract) {
        std::memset(pad_b_.data(), 0, row_bytes);
        std::memcpy(pad_b_.data(), pb, n_bytes - byte0);
        pb = pad_b_.data();
      }
    }
    // One inlined loop for each of the 8 pixels a row can start at in its first byte.
    RowLoad r{};
    switch (shift) {
      case 0:
        r = LoadRow<kSubtract, 0>(pf, pb, row_words, last_mask, row_now, row_before);
        break;
      case 1:
        r = LoadRow<kSubtract, 1>(pf, pb, row_words, last_mask, row_now, row_before);
        break;
      case 2:
        r = LoadRow<kSubtract, 2>(pf, pb, row_words, last_mask, row_now, row_before);
        break;
      case 3:
        r = LoadRow<kSubtract, 3>(pf, pb, row_words, last_mask, row_now, row_before);
        break;
      case 4:
        r = LoadRow<kSubtract, 4>(pf, pb, row_words, last_mask, row_now, row_before);
        break;
      case 5:
        r = LoadRow<kSubtract, 5>(pf, pb, row_words, last_mask, row_now, row_before);
        break;
      case 6:
        r = LoadRow<kSubtract, 6>(pf, pb, row_words, last_mask, row_now, row_before);
        break;
      default:
        r = LoadRow<kSubtract, 7>(pf, pb, row_words, last_mask, row_now, row_before);
        break;
    }
    any = r.any;
    changed = r.changed;
  };

  // Emits the runs of row y (in row_now), a run joining across the row's words.
  const auto emit_row = [&](int y) __attribute__((always_inline)) {
    int open_start = 0;
    int open_end = 0;  // [open_start, open_end): the run being extended; none while 0
    for (size_t k = 0; k < row_words; ++k) {
      uint64_t v = row_now[k];
      const int base = static_cast<int>(64 * k);
      while (v != 0) {
        const int lz = std::countl_zero(v);
        const int ones = std::countl_one(v << lz);
        const int start = base + lz;
        if (start != open_end) {
          if (open_end != 0) emit(y, open_start, open_end - 1);
          open_start = start;
        }
        open_end = start + ones;
        const int used = lz + ones;
        v = used >= 64 ? 0 : v & (~uint64_t{0} >> used);
      }
    }
    emit(y, open_start, open_end - 1);
  };

  // The first active pixel at or after pixel `from`, or pixel_count if none. Active pixels
  // are sparse: most blocks of words differ from the background nowhere, which one test of
  // their OR finds (clear_blocks.h; byte order matters only inside a nonzero word).
  const size_t full_words = pixel_count / 64;
  const auto find_active = [&](size_t from) __attribute__((always_inline)) {
    const auto first = [](uint64_t msb_first, size_t w) {
      return 64 * w + static_cast<size_t>(std::countl_zero(msb_first));
    };
    size_t w = from / 64;
    if (w < full_words && from % 64 != 0) {
      // The rest of a word whose first pixels are done.
      uint64_t d = LoadRaw(f + 8 * w);
      if constexpr (kSubtract) d ^= LoadRaw(b + 8 * w);
      if (const uint64_t m = MostSignificantFirst(d) & (~uint64_t{0} >> (from % 64)); m != 0) {
        return first(m, w);
      }
      ++w;
    }
    // Blocks of 16 words first, one test a block; the half that differs is found below.
    w = SkipClearBlocks(f, kSubtract ? b : nullptr, w, full_words);
    for (; w + 8 <= full_words; w += 8) {
      Bytes16 v[4];
      for (size_t k = 0; k < 4; ++k) {
        v[k] = Load16(f + 8 * w + 16 * k);
        if constexpr (kSubtract) v[k] ^= Load16(b + 8 * w + 16 * k);
      }
      const Bytes16 any = (v[0] | v[1]) | (v[2] | v[3]);
      if ((any[0] | any[1]) == 0) continue;
      for (size_t k = 0; k < 8; ++k) {
        if (const uint64_t d = v[k / 2][k % 2]; d != 0)
          return first(MostSignificantFirst(d), w + k);
      }
    }
    for (; w < full_words; ++w) {
      uint64_t d = LoadRaw(f + 8 * w);
      if constexpr (kSubtract) d ^= LoadRaw(b + 8 * w);
      if (d != 0) return first(MostSignificantFirst(d), w);
    }
    if (const size_t tail = n_bytes - 8 * full_words; tail > 0) {
      uint64_t d = LoadTail(f + 8 * full_words, tail);
      if constexpr (kSubtract) d ^= LoadTail(b + 8 * full_words, tail);
      // Padding bits past the last pixel are not pixels; pixels before `from` are done.
      d &= ~(~uint64_t{0} >> (pixel_count - 64 * full_words));
      if (from > 64 * full_words) d &= ~uint64_t{0} >> (from - 64 * full_words);
      if (d != 0) return first(d, full_words);
    }
    return pixel_count;
  };

  // Between the blocks that differ nowhere, rows one after another from the first active
  // pixel to the next row with none. A row that holds the same active pixels as the row
  // before it (a paddle's or the puck's rows after their first) repeats its runs.
  for (size_t from = 0; from < pixel_count;) {
    const size_t p = find_active(from);
    if (p >= pixel_count) break;
    size_t y = p / width;
    bool before = false;  // row_before holds row y - 1
    for (; y < height; ++y) {
      bool any = false;
      bool changed = false;
      load_row(y, any, changed);
      if (!any) break;
      if (before && !changed) {
        repeat_row(static_cast<int>(y));
      } else {
        begin_row(static_cast<int>(y));
        emit_row(static_cast<int>(y));
      }
      std::swap(row_now, row_before);
      before = true;
    }
    from = (y + 1) * width;
  }
  count_repeats();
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
