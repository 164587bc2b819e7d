#include "agent/perception/background_model.h"

#include <gtest/gtest.h>

namespace bootstrap::perception {
namespace {

TEST(BackgroundModel, ModeKeepsPixelsOnInMostFrames) {
  BackgroundModel model(20, 10);
  p2p::BitFrame wall(20, 10);
  wall.SetRowSpan(0, 0, 19);
  for (int t = 0; t < 5; ++t) {
    p2p::BitFrame f = wall;
    f.Set(t, 5, true);               // a mover: on in one frame each
    if (t < 3) f.Set(10, 5, true);   // on in 3 of 5 frames: mode on
    if (t < 2) f.Set(11, 5, true);   // on in 2 of 5 frames: mode off
    if (t == 0) f.Set(3, 0, false);  // a wall pixel missing once
    model.Observe(f);
  }
  EXPECT_EQ(model.frames(), 5);
  EXPECT_EQ(model.on_count(10, 5), 3u);
  p2p::BitFrame expected = wall;
  expected.Set(10, 5, true);
  EXPECT_EQ(model.Mode(), expected);
}

TEST(BackgroundModel, TieIsOff) {
  BackgroundModel model(8, 8);
  p2p::BitFrame on(8, 8);
  on.Set(4, 4, true);
  model.Observe(on);
  model.Observe(p2p::BitFrame(8, 8));
  EXPECT_FALSE(model.Mode().Get(4, 4));
}

}  // namespace
}  // namespace bootstrap::perception
