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
  while (labels_[i].parent != i) {
    labels_[i].parent = labels_[labels_[i].parent].parent;  // path halving
    i = labels_[i].parent;
  }
  return i;
}

void ComponentLabeler::EmitRun(int y, int x0, int x1) {
  if (y != cur_row_) {
    // Runs of the row above are the only candidates for joining.
    if (y == cur_row_ + 1) {
      above_.swap(row_runs_);
    } else {
      above_.clear();
    }
    row_runs_.clear();
    above_cursor_ = 0;
    cur_row_ = y;
  }
  // Runs above that end left of this one cannot reach it or any later run of this row.
  const size_t n_above = above_.size();
  while (above_cursor_ < n_above && above_[above_cursor_].x1 + reach_ < x0) ++above_cursor_;
  int label = -1;
  int shared = 0;  // pixel edges shared with runs of the row above
  for (size_t q = above_cursor_; q < n_above && above_[q].x0 <= x1 + reach_; ++q) {
    const int overlap = std::min(x1, above_[q].x1) - std::max(x0, above_[q].x0) + 1;
    if (overlap > 0) shared += overlap;
    const int other = Find(above_[q].label);
    if (label < 0) {
      label = other;
    } else if (other != label) {
      // The root with the larger index goes under the smaller (see RunLabel).
      labels_[std::max(label, other)].parent = std::min(label, other);
      label = std::min(label, other);
    }
  }
  const int len = x1 - x0 + 1;
  if (label < 0) {
    label = static_cast<int>(labels_.size());
    labels_.push_back(RunLabel{label, 0, 0, x0, x1, y, y, 0, 0});
  }
  row_runs_.push_back(Run{x0, x1, label});
  RunLabel& l = labels_[label];
  l.area += len;
  l.perimeter += 2 * len + 2 - 2 * shared;
  l.left = std::min(l.left, x0);
  l.right = std::max(l.right, x1);
  l.bottom = y;
  l.x2 += static_cast<int64_t>(len) * (x0 + x1);
  l.y += static_cast<int64_t>(len) * y;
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

void ComponentLabeler::ScanWord(uint64_t v, size_t base) {
  while (v != 0) {
    const int lz = std::countl_zero(v);
    const int ones = std::countl_one(v << lz);
    const size_t start = base + static_cast<size_t>(lz);
    const size_t end = start + static_cast<size_t>(ones) - 1;
    if (open_ && start == open_end_ + 1) {
      open_end_ = end;
    } else {
      if (open_) FlushLinearRun(open_start_, open_end_);
      open_ = true;
      open_start_ = start;
      open_end_ = end;
    }
    const int used = lz + ones;
    v = used >= 64 ? 0 : v & (~uint64_t{0} >> used);
  }
}

template <bool kSubtract>
void ComponentLabeler::Scan(const uint8_t* f, const uint8_t* b, size_t n_bytes) {
  const size_t full_words = n_bytes / 8;
  const auto raw_diff = [f, b](size_t word) {
    const uint64_t v = LoadRaw(f + 8 * word);
    if constexpr (kSubtract) return v ^ LoadRaw(b + 8 * word);
    return v;
  };
  // Active pixels are sparse: most blocks of eight words differ from the background nowhere,
  // which one test of their OR finds (byte order matters only inside a nonzero word).
  size_t w = 0;
  for (; w + 8 <= full_words; w += 8) {
    uint64_t any = 0;
    for (size_t k = 0; k < 8; ++k) any |= raw_diff(w + k);
    if (any == 0) continue;
    for (size_t k = 0; k < 8; ++k) {
      if (const uint64_t v = raw_diff(w + k); v != 0) {
        ScanWord(MostSignificantFirst(v), 64 * (w + k));
      }
    }
  }
  for (; w < full_words; ++w) {
    if (const uint64_t v = raw_diff(w); v != 0) ScanWord(MostSignificantFirst(v), 64 * w);
  }
  if (const size_t tail = n_bytes - 8 * full_words; tail > 0) {
    uint64_t v = LoadTail(f + 8 * full_words, tail);
    if constexpr (kSubtract) v ^= LoadTail(b + 8 * full_words, tail);
    // Padding bits past the last pixel are not pixels.
    const size_t valid = pixel_count_ - 64 * full_words;
    if (valid < 64) v &= ~(~uint64_t{0} >> valid);
    if (v != 0) ScanWord(v, 64 * full_words);
  }
  if (open_) FlushLinearRun(open_start_, open_end_);
}

void ComponentLabeler::Collect() {
  // Labels in index order: a label's root comes before it, so its sums are added to a root
  // that is final, and the roots, in order, are the components in raster order.
  for (size_t i = 0; i < labels_.size(); ++i) {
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
  for (size_t i = 0; i < labels_.size(); ++i) {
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
  above_.clear();
  row_runs_.clear();
  labels_.clear();
  components_.clear();
  width_ = frame.width();
  pixel_count_ = frame.pixel_count();
  reach_ = connectivity == Connectivity::kEight ? 1 : 0;
  row_ = 0;
  row_start_ = 0;
  cur_row_ = -2;
  above_cursor_ = 0;
  open_ = false;
  open_start_ = open_end_ = 0;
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
