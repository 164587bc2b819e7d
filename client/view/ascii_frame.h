#pragma once

// Text rendering of a frame for terminals (pong-view --ascii).

#include <string>

#include "pong/common/bit_frame.h"

namespace pong::view {

// Size of the block of pixels one character stands for.
struct AsciiCell {
  int width = 4;   // pixels per character, horizontally (>= 1)
  int height = 8;  // pixels per character (line), vertically (>= 1)
};

// Renders `frame` as ceil(height / cell.height) lines of ceil(width / cell.width) characters,
// each line ending in '\n': '#' where any pixel of the cell is on, '.' where none is. With a
// 1 x 1 cell, character (x, y) is pixel (x, y). Appends to `out` (cleared first), reusing its
// capacity.
void RenderAscii(const p2p::BitFrame& frame, AsciiCell cell, std::string& out);

}  // namespace pong::view
