#include "agent/perception/background_model.h"

#include <gtest/gtest.h>

namespace bootstrap::perception {
namespace {

TEST(BackgroundModel, ModeKeepsPixelsOnInMostFrames) {
  BackgroundModel model(20, 10, 8);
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
  BackgroundModel model(8, 8, 8);
  p2p::BitFrame on(8, 8);
  on.Set(4, 4, true);
  model.Observe(on);
  model.Observe(p2p::BitFrame(8, 8));
  EXPECT_FALSE(model.Mode().Get(4, 4));
}

// A pixel on in most frames but off for a long stretch is a mover at rest (a paddle against a
// wall), not background; one off for single frames (pixel noise) stays background.
TEST(BackgroundModel, LongOffRunIsNotBackground) {
  BackgroundModel model(4, 1, 3);
  for (int t = 0; t < 20; ++t) {
    p2p::BitFrame f(4, 1);
    f.Set(0, 0, t % 5 != 0);        // off in single frames: background
    f.Set(1, 0, t < 8 || t >= 12);  // on in 16 of 20, off 4 in a row: not
    f.Set(2, 0, t >= 3);            // off in the first 3 frames only: background
    f.Set(3, 0, t < 16);            // off in the last 4 frames: not
    model.Observe(f);
  }
  EXPECT_EQ(model.longest_off_run(0, 0), 1u);
  EXPECT_EQ(model.longest_off_run(1, 0), 4u);
  EXPECT_EQ(model.longest_off_run(2, 0), 3u);
  EXPECT_EQ(model.longest_off_run(3, 0), 4u);
  p2p::BitFrame expected(4, 1);
  expected.Set(0, 0, true);
  expected.Set(2, 0, true);
  EXPECT_EQ(model.Mode(), expected);
}

}  // namespace
}  // namespace bootstrap::perception
