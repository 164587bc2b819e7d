// ContactSplitter on hand-made frames: a paddle and a puck that touch form one component; the
// splitter finds each where its pixels are.
#include "agent/perception/contact_split.h"

#include <gtest/gtest.h>

#include <vector>

#include "pong/common/bit_frame.h"

namespace bootstrap::perception {
namespace {

void Fill(p2p::BitFrame& frame, int left, int top, int width, int height) {
  for (int y = top; y < top + height; ++y) frame.SetRowSpan(y, left, left + width - 1);
}

// A 4 x 30 paddle pinned at column 10, and a 4 x 4 puck.
std::vector<ContactObject> PaddleAndPuck(double puck_x, double puck_y) {
  ContactObject paddle;
  paddle.width = 4;
  paddle.height = 30;
  paddle.pinned_left = 10;
  paddle.predicted_x = 11.5;
  paddle.predicted_y = 64.5;
  ContactObject puck;
  puck.width = 4;
  puck.height = 4;
  puck.predicted_x = puck_x;
  puck.predicted_y = puck_y;
  return {puck, paddle};  // the splitter places the larger first whatever the order
}

TEST(ContactSplit, SplitsAPuckTouchingAPaddle) {
  p2p::BitFrame frame(60, 120);
  const p2p::BitFrame background(60, 120);
  Fill(frame, 10, 52, 4, 30);  // paddle rows 52-81
  Fill(frame, 14, 78, 4, 4);   // puck rows 78-81, against the paddle's face
  std::vector<ContactObject> objects = PaddleAndPuck(20, 75);
  ContactSplitter splitter;
  splitter.Split(frame, background, {10, 52, 8, 30}, 3, objects);
  ASSERT_TRUE(objects[0].placed);
  ASSERT_TRUE(objects[1].placed);
  EXPECT_EQ(objects[1].box, (BoundingBox{10, 52, 4, 30}));
  EXPECT_EQ(objects[0].box, (BoundingBox{14, 78, 4, 4}));
}

TEST(ContactSplit, PuckBeyondThePaddlesEndLeavesThePaddleInPlace) {
  p2p::BitFrame frame(60, 120);
  const p2p::BitFrame background(60, 120);
  Fill(frame, 10, 40, 4, 30);  // paddle rows 40-69
  Fill(frame, 14, 68, 4, 4);   // puck rows 68-71: two rows below the paddle's end
  std::vector<ContactObject> objects = PaddleAndPuck(16, 66);
  ContactSplitter splitter;
  splitter.Split(frame, background, {10, 40, 8, 32}, 3, objects);
  ASSERT_TRUE(objects[0].placed && objects[1].placed);
  EXPECT_EQ(objects[1].box, (BoundingBox{10, 40, 4, 30}));
  EXPECT_EQ(objects[0].box, (BoundingBox{14, 68, 4, 4}));
}

TEST(ContactSplit, AHiddenPuckIsNotPlaced) {
  p2p::BitFrame frame(60, 120);
  const p2p::BitFrame background(60, 120);
  Fill(frame, 10, 40, 4, 30);  // the puck lies wholly over the paddle: no pixel of its own
  std::vector<ContactObject> objects = PaddleAndPuck(11.5, 50);
  ContactSplitter splitter;
  splitter.Split(frame, background, {10, 40, 4, 30}, 3, objects);
  EXPECT_TRUE(objects[1].placed);
  EXPECT_FALSE(objects[0].placed);
}

TEST(ContactSplit, ActivePixelsAreFrameXorBackground) {
  p2p::BitFrame frame(60, 120);
  p2p::BitFrame background(60, 120);
  Fill(background, 0, 0, 60, 2);  // a wall, on in both: not active
  Fill(frame, 0, 0, 60, 2);
  Fill(frame, 10, 2, 4, 30);
  Fill(frame, 14, 2, 4, 4);
  std::vector<ContactObject> objects = PaddleAndPuck(16, 4);
  ContactSplitter splitter;
  splitter.Split(frame, background, {10, 0, 8, 32}, 3, objects);
  ASSERT_TRUE(objects[0].placed && objects[1].placed);
  EXPECT_EQ(objects[1].box, (BoundingBox{10, 2, 4, 30}));
  EXPECT_EQ(objects[0].box, (BoundingBox{14, 2, 4, 4}));
}

TEST(ContactSplit, RectangleSidesFromNoisyMeans) {
  const RectangleSidesResult puck = RectangleSides(16.05, 16.2);
  EXPECT_EQ(puck.short_side, 4);
  EXPECT_EQ(puck.long_side, 4);
  const RectangleSidesResult paddle = RectangleSides(120.1, 68.3);
  EXPECT_EQ(paddle.short_side, 4);
  EXPECT_EQ(paddle.long_side, 30);
  const RectangleSidesResult big = RectangleSides(200, 90);
  EXPECT_EQ(big.short_side, 5);
  EXPECT_EQ(big.long_side, 40);
}

}  // namespace
}  // namespace bootstrap::perception
