#pragma once

// Helpers of the world's unit tests.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <utility>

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

}  // namespace pong::world::test_support
