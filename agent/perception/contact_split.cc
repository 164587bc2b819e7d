#include "agent/perception/contact_split.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace bootstrap::perception {

RectangleSidesResult RectangleSides(double area, double perimeter) {
  RectangleSidesResult best{1, std::max(1, static_cast<int>(std::lround(area)))};
  double best_score = std::numeric_limits<double>::infinity();
  for (int a = 1; a * a <= area + 1; ++a) {
    const int b = std::max(a, static_cast<int>(std::lround(area / a)));
    const double score = std::abs(a * b - area) / area +
                         std::abs(2.0 * (a + b) - perimeter) / std::max(perimeter, 1.0);
    if (score < best_score) {
      best_score = score;
      best = {a, b};
    }
  }
  return best;
}

void ContactSplitter::Split(p2p::BitFrameView frame, p2p::BitFrameView background,
                            const BoundingBox& box, int min_pixels,
                            std::span<ContactObject> objects) {
  const int w = box.width;
  const int h = box.height;
  const auto stride = static_cast<size_t>(w) + 1;
  free_.assign(static_cast<size_t>(w) * static_cast<size_t>(h), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool active =
          frame.Get(box.left + x, box.top + y) != background.Get(box.left + x, box.top + y);
      free_[static_cast<size_t>(y) * w + x] = active ? 1 : 0;
    }
  }

  order_.resize(objects.size());
  for (size_t i = 0; i < order_.size(); ++i) order_[i] = i;
  std::stable_sort(order_.begin(), order_.end(), [&](size_t a, size_t b) {
    return objects[a].width * objects[a].height > objects[b].width * objects[b].height;
  });

  for (size_t i : order_) {
    ContactObject& o = objects[i];
    o.placed = false;
    // Rectangle origins relative to the box: every origin that keeps the rectangle inside, or
    // only the pinned one.
    int x0 = 0;
    int x1 = w - o.width;
    int y0 = 0;
    int y1 = h - o.height;
    if (o.pinned_left) x0 = x1 = *o.pinned_left - box.left;
    if (o.pinned_top) y0 = y1 = *o.pinned_top - box.top;
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    x1 = std::min(x1, w - o.width);
    y1 = std::min(y1, h - o.height);
    if (o.width < 1 || o.height < 1 || x0 > x1 || y0 > y1) continue;

    sums_.assign(stride * (static_cast<size_t>(h) + 1), 0);
    for (int y = 0; y < h; ++y) {
      int row = 0;
      for (int x = 0; x < w; ++x) {
        row += free_[static_cast<size_t>(y) * w + x];
        sums_[(static_cast<size_t>(y) + 1) * stride + x + 1] =
            sums_[static_cast<size_t>(y) * stride + x + 1] + row;
      }
    }
    auto covered = [&](int x, int y) {
      const size_t top = static_cast<size_t>(y) * stride;
      const size_t bottom = static_cast<size_t>(y + o.height) * stride;
      return sums_[bottom + x + o.width] - sums_[bottom + x] - sums_[top + x + o.width] +
             sums_[top + x];
    };
    int best_count = -1;
    double best_distance = std::numeric_limits<double>::infinity();
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const int count = covered(x, y);
        const double dx = box.left + x + (o.width - 1) / 2.0 - o.predicted_x;
        const double dy = box.top + y + (o.height - 1) / 2.0 - o.predicted_y;
        const double distance = dx * dx + dy * dy;
        if (count > best_count || (count == best_count && distance < best_distance)) {
          best_count = count;
          best_distance = distance;
          o.box = {box.left + x, box.top + y, o.width, o.height};
        }
      }
    }
    if (best_count < min_pixels) continue;
    o.placed = true;
    for (int y = o.box.top - box.top; y <= o.box.bottom() - box.top; ++y) {
      for (int x = o.box.left - box.left; x <= o.box.right() - box.left; ++x) {
        free_[static_cast<size_t>(y) * w + x] = 0;
      }
    }
  }
}

}  // namespace bootstrap::perception
