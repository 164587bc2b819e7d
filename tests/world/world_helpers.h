#pragma once

// Helpers of the world's unit tests.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "server/world/world.h"

namespace pong::world::test_support {

// A world made from `config` and `seed`; a failure to make it fails the test.
inline World MakeWorld(const WorldConfig& config = {}, uint64_t seed = 7) {
  auto world = World::Create(config, seed);
  EXPECT_TRUE(world.ok()) << world.status().message();
  return std::move(world).value();
}

// A coordinate rounded to the pixel it is drawn at.
inline int RoundPx(double v) { return static_cast<int>(std::floor(v + 0.5)); }

// Plays `steps` random actions on `world` (reset when an episode ends), rendering each frame,
// and checks what the world says of it: frames_rendered() counts the frames, RedrawnRows() is in
// increasing order and apart, and every row that differs from the frame before lies in it.
inline void ExpectRedrawnRowsHoldTheChanges(World& world, int steps, uint64_t seed) {
  p2p::Rng rng(seed);
  p2p::BitFrame previous = world.Render();
  for (int i = 0; i < steps; ++i) {
    if (world.episode_over()) {
      world.Reset();
    } else {
      world.Step(static_cast<Action>(rng.UniformInt(kNumActions)));
    }
    const uint64_t before = world.frames_rendered();
    const p2p::BitFrame& frame = world.Render();
    ASSERT_EQ(world.frames_rendered(), before + 1) << "step " << i;
    const World::RowRanges redrawn = world.RedrawnRows();
    const auto rows = redrawn.rows();
    for (size_t k = 0; k < rows.size(); ++k) {
      ASSERT_LT(rows[k].first, rows[k].last) << "step " << i;
      ASSERT_TRUE(k == 0 || rows[k - 1].last < rows[k].first) << "step " << i << ": not apart";
    }
    for (int y = 0; y < frame.height(); ++y) {
      bool differs = false;
      for (int x = 0; x < frame.width() && !differs; ++x) {
        differs = frame.Get(x, y) != previous.Get(x, y);
      }
      if (!differs) continue;
      const bool held = std::any_of(rows.begin(), rows.end(),
                                    [y](const auto& r) { return r.first <= y && y < r.last; });
      ASSERT_TRUE(held) << "step " << i << ": row " << y << " changed but is not redrawn";
    }
    previous = frame;
  }
}

}  // namespace pong::world::test_support
