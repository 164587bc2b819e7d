#pragma once

// ContactSplitter: where each object is inside one component that holds several (the puck
// touching a paddle: their pixels join into one component, so the component's centroid is
// neither object's).
//
// Each object is known by its shape, a width x height rectangle (RectangleSides of its learned
// area and perimeter), and optionally by a pinned column or row (a static x or y percept: the
// object cannot have moved along it). The objects are placed one at a time, largest first:
// each goes where its rectangle covers the most active pixels of the component's box that no
// object placed before claimed; ties go to the placement nearest the object's predicted
// centre, then to the first in raster order. An object whose best placement covers fewer than
// `min_pixels` such pixels is not placed (nothing of it is visible). Its centroid is the
// rectangle's centre, which is a whole rectangle's centroid. Only active pixels (frame XOR
// background) inside the box are read: the agent still sees nothing but pixels.

#include <optional>
#include <span>
#include <vector>

#include "agent/perception/components.h"
#include "pong/common/bit_frame.h"

namespace bootstrap::perception {

// The sides (short, long) of the whole-pixel rectangle whose area and crack perimeter are
// nearest, relatively, to `area` and `perimeter` (an object's means over the learning period,
// which pixel noise moves off integers: 16.05 and 16.2 are a 4 x 4 square). area >= 1.
struct RectangleSidesResult {
  int short_side = 0;
  int long_side = 0;
};
RectangleSidesResult RectangleSides(double area, double perimeter);

// One object to place, and where it was placed.
struct ContactObject {
  int width = 0;
  int height = 0;
  std::optional<int> pinned_left;  // the rectangle's first column, when x is static
  std::optional<int> pinned_top;   // its first row, when y is static
  double predicted_x = 0;          // centre expected from the object's own motion
  double predicted_y = 0;
  // Output: the rectangle, valid when `placed` (false when the rectangle cannot lie inside
  // the component's box, e.g. the component is clipped by the frame border, or covers fewer
  // than min_pixels unclaimed active pixels).
  BoundingBox box;
  bool placed = false;
};

class ContactSplitter {
 public:
  // Places `objects` (see the file comment) on the active pixels of `frame` against
  // `background` inside `box`; min_pixels >= 1. Reuses its scratch, so it allocates only for a
  // larger box than any before.
  void Split(p2p::BitFrameView frame, p2p::BitFrameView background, const BoundingBox& box,
             int min_pixels, std::span<ContactObject> objects);

 private:
  // Unclaimed active pixels of the box, row-major, and their summed-area table
  // ((width + 1) x (height + 1), a leading zero row and column).
  std::vector<uint8_t> free_;
  std::vector<int> sums_;
  std::vector<size_t> order_;
};

}  // namespace bootstrap::perception
