#pragma once

// Connected components of active pixels and their percepts (paper section II.A).
//
// Active pixels are the pixels of a frame that differ from the static-world model
// (background): frame XOR background, computed on the packed bits, 1024 pixels at a time
// where nothing differs. From the first active pixel such a test finds, the labeler takes
// rows one after another (frame XOR background aligned to the row, 64 pixels a word) until a
// row has none; it groups a row's set bits into horizontal runs and labels each run from the
// runs it touches in the row above (the classic two-row run labeling): a run touching none
// starts a label, a run touching several joins their labels in a union-find. A row whose
// words equal the row above's (a paddle's rows after its first) repeats its runs with no run
// visited. Each label sums its runs' percepts as they come (a strip of runs with the same
// columns, such as a paddle's, once where the strip ends), so no run is kept beyond the next
// row and no pass over pixels or runs follows the scan. It finds
// exactly the components of cv::connectedComponentsWithStats with the same connectivity
// (tests/perception compares them on random frames and on frames of play), without building a
// label image.
//
// Percepts of a component (pixel (x, y) is column x, row y; all in pixel-index coordinates):
// - centroid_x, centroid_y: the mean column and the mean row of its pixels (as OpenCV's
//   centroids), e.g. a 4 x 4 square at columns 10-13 has centroid_x = 11.5;
// - area: its number of pixels;
// - perimeter: the crack length, the number of pixel edges between a pixel of the component
//   and a pixel not in it, the frame border counting as outside (4 x 4 square: 16;
//   4 x 30 bar: 68; one pixel: 4). Pixels that touch only diagonally share no edge;
// - box: the bounding box (as OpenCV's CC_STAT_LEFT/TOP/WIDTH/HEIGHT).

#include <cstdint>
#include <vector>

#include "pong/common/bit_frame.h"

namespace bootstrap::perception {

// Which neighbours join pixels into one component: the 4 edge neighbours, or the 8 edge and
// corner neighbours (OpenCV's connectivity 4 / 8).
enum class Connectivity : uint8_t { kFour = 4, kEight = 8 };

// An axis-aligned box of pixels: columns [left, left + width), rows [top, top + height).
struct BoundingBox {
  int left = 0;
  int top = 0;
  int width = 0;
  int height = 0;

  int right() const { return left + width - 1; }   // last column, inclusive
  int bottom() const { return top + height - 1; }  // last row, inclusive
  // True when the boxes, each grown by `margin` pixels on every side, share a pixel.
  bool Intersects(const BoundingBox& o, double margin = 0) const {
    return left - margin <= o.right() + margin && o.left - margin <= right() + margin &&
           top - margin <= o.bottom() + margin && o.top - margin <= bottom() + margin;
  }
  friend bool operator==(const BoundingBox&, const BoundingBox&) = default;
};

// One connected component of active pixels and its percepts (definitions above).
struct Component {
  double centroid_x = 0;
  double centroid_y = 0;
  int area = 0;
  int perimeter = 0;
  BoundingBox box;

  // True when the component touches the frame border: part of the object may be outside the
  // frame, so its shape percepts are not the object's.
  bool TouchesBorder(int frame_width, int frame_height) const {
    return box.left == 0 || box.top == 0 || box.right() == frame_width - 1 ||
           box.bottom() == frame_height - 1;
  }
};

// Labels connected components. Holds its scratch buffers, so after the first frames a call
// allocates nothing. Not thread-safe; one per perceiver.
class ComponentLabeler {
 public:
  // The components of the active pixels of `frame` against `background` (same size), in
  // raster order of their first pixel (topmost row, then leftmost column). The reference is
  // valid until the next call.
  const std::vector<Component>& Label(p2p::BitFrameView frame, p2p::BitFrameView background,
                                      Connectivity connectivity = Connectivity::kEight);
  // As above, without the components of fewer than `min_area` pixels (noise, e.g. flipped
  // pixels; min_area >= 1). active_pixels() still counts every active pixel.
  const std::vector<Component>& Label(p2p::BitFrameView frame, p2p::BitFrameView background,
                                      Connectivity connectivity, int min_area);
  // The components of the on-pixels of `frame` (an all-off background).
  const std::vector<Component>& Label(p2p::BitFrameView frame,
                                      Connectivity connectivity = Connectivity::kEight);

  // Active pixels in the last labelled frame (every component together).
  int active_pixels() const { return active_pixels_; }

 private:
  // A maximal horizontal run of active pixels in one row and its provisional label. A run
  // with the same columns as the only run it touches in the row above continues that run's
  // strip (a paddle is one strip of identical runs): its sums are deferred, and `extra` counts
  // the rows of the strip not yet added to the label, -1 once the strip went on below.
  struct Run {
    int x0;
    int x1;  // inclusive
    int label;
    int extra;
  };

  // A provisional label: a node of the union-find over labels, and the percepts' sums of the
  // runs given it. Labels are made in raster order of their first run and a union puts the
  // larger root under the smaller, so a set's root is the label of its first run in raster
  // order, and roots in index order are the components in raster order of their first pixel.
  struct RunLabel {
    int parent;
    int area;
    int perimeter;
    int left;
    int right;  // inclusive
    int top;
    int bottom;  // inclusive
    int64_t x2;  // sum over pixels of 2x
    int64_t y;   // sum over pixels of y
  };

  const std::vector<Component>& LabelImpl(p2p::BitFrameView frame,
                                          const p2p::BitFrameView* background,
                                          Connectivity connectivity);
  template <bool kSubtract>
  void Scan(const uint8_t* frame, const uint8_t* background, size_t n_bytes);
  int Find(int i);
  void Collect();

  // Scratch for the runs of two consecutive rows (the one above and the current one), sized
  // for the most runs a row can hold.
  std::vector<Run> above_;
  std::vector<Run> row_runs_;
  // Scratch for the active pixels of two consecutive rows, and for the frame's and the
  // background's last bytes padded with zeros.
  std::vector<uint64_t> row_bits_;
  std::vector<uint8_t> pad_f_;
  std::vector<uint8_t> pad_b_;
  // The labels of the last frame are labels_[0, n_labels_); the rest is capacity kept.
  std::vector<RunLabel> labels_;
  int n_labels_ = 0;
  std::vector<Component> components_;
  int width_ = 0;
  size_t pixel_count_ = 0;
  int reach_ = 1;  // 1 for 8-connectivity (diagonals join), 0 for 4-connectivity
  int active_pixels_ = 0;
};

}  // namespace bootstrap::perception
