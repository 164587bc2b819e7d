#pragma once

// Hand-made frames for the perception unit tests.

#include "pong/common/bit_frame.h"

namespace bootstrap::perception::test_support {

// Sets the w x h rectangle whose top-left pixel is (x, y).
inline void FillRect(p2p::BitFrame& f, int x, int y, int w, int h) {
  for (int r = y; r < y + h; ++r) f.SetRowSpan(r, x, x + w - 1);
}

}  // namespace bootstrap::perception::test_support
