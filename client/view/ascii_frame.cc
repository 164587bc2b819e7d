#include "client/view/ascii_frame.h"

#include <algorithm>

namespace pong::view {

void RenderAscii(const p2p::BitFrame& frame, AsciiCell cell, std::string& out) {
  out.clear();
  const int cols = (frame.width() + cell.width - 1) / cell.width;
  const int rows = (frame.height() + cell.height - 1) / cell.height;
  out.reserve(static_cast<size_t>(rows) * (cols + 1));
  for (int r = 0; r < rows; ++r) {
    const int y1 = std::min(frame.height(), (r + 1) * cell.height);
    for (int c = 0; c < cols; ++c) {
      const int x1 = std::min(frame.width(), (c + 1) * cell.width);
      bool on = false;
      for (int y = r * cell.height; y < y1 && !on; ++y) {
        for (int x = c * cell.width; x < x1 && !on; ++x) on = frame.Get(x, y);
      }
      out.push_back(on ? '#' : '.');
    }
    out.push_back('\n');
  }
}

}  // namespace pong::view
