#include "agent/perception/components.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "agent/perception/babbler.h"
#include "pong/common/rng.h"
#include "tests/perception/hand_frames.h"
#include "tests/perception/local_learning.h"

#if P2P_WITH_OPENCV  // the comparison with OpenCV's labelling, where the viewer is built
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "client/view/frame_image.h"
#endif

namespace bootstrap::perception {
namespace {

using test_support::FillRect;

TEST(ComponentLabeler, EmptyFrameHasNoComponents) {
  p2p::BitFrame frame(300, 200);
  ComponentLabeler labeler;
  EXPECT_TRUE(labeler.Label(frame).empty());
  EXPECT_EQ(labeler.active_pixels(), 0);
}

TEST(ComponentLabeler, SquarePerceptsMatchTheDocumentedDefinitions) {
  p2p::BitFrame frame(300, 200);
  FillRect(frame, 10, 20, 4, 4);    // a puck
  FillRect(frame, 286, 85, 4, 30);  // a paddle
  frame.Set(150, 100, true);        // one pixel
  ComponentLabeler labeler;
  const std::vector<Component>& c = labeler.Label(frame);
  ASSERT_EQ(c.size(), 3u);
  // Raster order of first pixel: the square (row 20), the bar (row 85), the pixel (row 100).
  EXPECT_DOUBLE_EQ(c[0].centroid_x, 11.5);
  EXPECT_DOUBLE_EQ(c[0].centroid_y, 21.5);
  EXPECT_EQ(c[0].area, 16);
  EXPECT_EQ(c[0].perimeter, 16);
  EXPECT_EQ(c[0].box, (BoundingBox{10, 20, 4, 4}));
  EXPECT_DOUBLE_EQ(c[1].centroid_x, 287.5);
  EXPECT_DOUBLE_EQ(c[1].centroid_y, 99.5);
  EXPECT_EQ(c[1].area, 120);
  EXPECT_EQ(c[1].perimeter, 68);
  EXPECT_EQ(c[2].area, 1);
  EXPECT_EQ(c[2].perimeter, 4);
  EXPECT_EQ(labeler.active_pixels(), 137);
}

TEST(ComponentLabeler, TouchingBlobsAreOneComponent) {
  p2p::BitFrame frame(300, 200);
  FillRect(frame, 10, 85, 4, 30);  // paddle, columns 10-13
  FillRect(frame, 14, 90, 4, 4);   // puck against its face
  ComponentLabeler labeler;
  const std::vector<Component>& c = labeler.Label(frame);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].area, 136);
  // Bar 68 + square 16 - 2 x 4 shared edges.
  EXPECT_EQ(c[0].perimeter, 76);
  EXPECT_EQ(c[0].box, (BoundingBox{10, 85, 8, 30}));
}

TEST(ComponentLabeler, DiagonalTouchJoinsOnlyWithEightConnectivity) {
  p2p::BitFrame frame(64, 64);
  FillRect(frame, 10, 10, 4, 4);
  FillRect(frame, 14, 14, 4, 4);  // corner to corner with the first
  ComponentLabeler labeler;
  const std::vector<Component>& eight = labeler.Label(frame, Connectivity::kEight);
  ASSERT_EQ(eight.size(), 1u);
  EXPECT_EQ(eight[0].area, 32);
  EXPECT_EQ(eight[0].perimeter, 32);  // no shared edge across a corner
  const std::vector<Component>& four = labeler.Label(frame, Connectivity::kFour);
  ASSERT_EQ(four.size(), 2u);
  EXPECT_EQ(four[0].area, 16);
  EXPECT_EQ(four[1].area, 16);
}

TEST(ComponentLabeler, BlobAtTheFrameEdgeIsClippedAndCountsTheBorder) {
  p2p::BitFrame frame(300, 200);
  FillRect(frame, 298, 50, 2, 4);  // half a puck leaving through the right end
  ComponentLabeler labeler;
  const std::vector<Component>& c = labeler.Label(frame);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].area, 8);
  EXPECT_EQ(c[0].perimeter, 12);  // the border edges count as outside
  EXPECT_DOUBLE_EQ(c[0].centroid_x, 298.5);
  EXPECT_TRUE(c[0].TouchesBorder(300, 200));
  FillRect(frame, 100, 100, 4, 4);
  const std::vector<Component>& two = labeler.Label(frame);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_FALSE(two[1].TouchesBorder(300, 200));
}

TEST(ComponentLabeler, RunsSplitAtRowEnds) {
  // Pixels at the end of one row and the start of the next are consecutive bits but not
  // neighbours.
  p2p::BitFrame frame(300, 200);
  frame.Set(299, 10, true);
  frame.Set(0, 11, true);
  ComponentLabeler labeler;
  EXPECT_EQ(labeler.Label(frame).size(), 2u);
}

TEST(ComponentLabeler, SubtractsTheBackground) {
  p2p::BitFrame background(300, 200);
  FillRect(background, 0, 0, 300, 2);
  FillRect(background, 0, 198, 300, 2);
  p2p::BitFrame frame = background;
  FillRect(frame, 140, 100, 4, 4);
  frame.Set(5, 0, false);  // a wall pixel missing is active too
  ComponentLabeler labeler;
  const std::vector<Component>& c = labeler.Label(frame, background);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].area, 1);
  EXPECT_EQ(c[0].box, (BoundingBox{5, 0, 1, 1}));
  EXPECT_EQ(c[1].area, 16);
}

#if P2P_WITH_OPENCV
// Crack perimeter computed from a label image, for the comparison below.
std::vector<int> PerimetersFromLabels(const cv::Mat& labels, int n) {
  std::vector<int> perimeter(n, 0);
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) {
      const int l = labels.at<int>(y, x);
      if (l == 0) continue;
      const int dx[] = {1, -1, 0, 0};
      const int dy[] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int nx = x + dx[k];
        const int ny = y + dy[k];
        const bool inside = nx >= 0 && ny >= 0 && nx < labels.cols && ny < labels.rows;
        if (!inside || labels.at<int>(ny, nx) != l) ++perimeter[l];
      }
    }
  }
  return perimeter;
}

using Summary = std::tuple<int, int, int, int, int, int, double, double>;

// Sorted (box, area, perimeter, centroid) of every component.
std::vector<Summary> Summaries(const std::vector<Component>& cs) {
  std::vector<Summary> out;
  out.reserve(cs.size());
  for (const Component& c : cs) {
    out.emplace_back(c.box.top, c.box.left, c.box.width, c.box.height, c.area, c.perimeter,
                     c.centroid_x, c.centroid_y);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void ExpectSameAsOpenCv(const p2p::BitFrame& frame, Connectivity connectivity) {
  const cv::Mat image = pong::view::ToMat(frame, 1);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(image, labels, stats, centroids,
                                                 static_cast<int>(connectivity), CV_32S);
  const std::vector<int> perimeters = PerimetersFromLabels(labels, n);
  std::vector<Component> expected;
  for (int l = 1; l < n; ++l) {
    Component c;
    c.box = {stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP),
             stats.at<int>(l, cv::CC_STAT_WIDTH), stats.at<int>(l, cv::CC_STAT_HEIGHT)};
    c.area = stats.at<int>(l, cv::CC_STAT_AREA);
    c.perimeter = perimeters[l];
    c.centroid_x = centroids.at<double>(l, 0);
    c.centroid_y = centroids.at<double>(l, 1);
    expected.push_back(c);
  }
  ComponentLabeler labeler;
  const std::vector<Summary> got = Summaries(labeler.Label(frame, connectivity));
  const std::vector<Summary> want = Summaries(expected);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(std::get<0>(got[i]), std::get<0>(want[i]));
    EXPECT_EQ(std::get<1>(got[i]), std::get<1>(want[i]));
    EXPECT_EQ(std::get<2>(got[i]), std::get<2>(want[i]));
    EXPECT_EQ(std::get<3>(got[i]), std::get<3>(want[i]));
    EXPECT_EQ(std::get<4>(got[i]), std::get<4>(want[i]));
    EXPECT_EQ(std::get<5>(got[i]), std::get<5>(want[i]));
    EXPECT_NEAR(std::get<6>(got[i]), std::get<6>(want[i]), 1e-9);
    EXPECT_NEAR(std::get<7>(got[i]), std::get<7>(want[i]), 1e-9);
  }
}

TEST(ComponentLabeler, SameComponentsAsOpenCvOnRandomFrames) {
  p2p::Rng rng(7);
  // Sizes whose rows do and do not align with bytes and words; densities from sparse noise
  // to a percolating mess; random rectangles on top.
  const int sizes[][2] = {{300, 200}, {64, 64}, {37, 23}, {1, 50}, {129, 3}};
  const double densities[] = {0.001, 0.05, 0.3, 0.6};
  for (const auto& size : sizes) {
    for (double density : densities) {
      for (int trial = 0; trial < 3; ++trial) {
        p2p::BitFrame frame(size[0], size[1]);
        for (int y = 0; y < size[1]; ++y) {
          for (int x = 0; x < size[0]; ++x) {
            if (rng.Bernoulli(density)) frame.Set(x, y, true);
          }
        }
        for (int r = 0; r < 5; ++r) {
          FillRect(frame, static_cast<int>(rng.UniformInt(size[0])),
                   static_cast<int>(rng.UniformInt(size[1])),
                   1 + static_cast<int>(rng.UniformInt(8)),
                   1 + static_cast<int>(rng.UniformInt(8)));
        }
        SCOPED_TRACE(::testing::Message() << size[0] << "x" << size[1] << " p=" << density);
        ExpectSameAsOpenCv(frame, Connectivity::kEight);
        ExpectSameAsOpenCv(frame, Connectivity::kFour);
      }
    }
  }
}
#endif  // P2P_WITH_OPENCV

// The components of frame XOR background by flood fill from each unlabelled active pixel in
// raster order: an independent reference for the labeler's output order and exact percepts.
std::vector<Component> FloodFill(const p2p::BitFrame& frame, const p2p::BitFrame& background,
                                 Connectivity connectivity) {
  const int w = frame.width();
  const int h = frame.height();
  const auto active = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h && frame.Get(x, y) != background.Get(x, y);
  };
  std::vector<int> label(static_cast<size_t>(w) * h, -1);
  std::vector<Component> out;
  for (int y0 = 0; y0 < h; ++y0) {
    for (int x0 = 0; x0 < w; ++x0) {
      if (!active(x0, y0) || label[static_cast<size_t>(y0) * w + x0] >= 0) continue;
      const int id = static_cast<int>(out.size());
      std::vector<std::pair<int, int>> stack = {{x0, y0}};
      label[static_cast<size_t>(y0) * w + x0] = id;
      int64_t sum_x = 0;
      int64_t sum_y = 0;
      int left = x0, right = x0, top = y0, bottom = y0, area = 0, perimeter = 0;
      while (!stack.empty()) {
        const auto [x, y] = stack.back();
        stack.pop_back();
        ++area;
        sum_x += x;
        sum_y += y;
        left = std::min(left, x);
        right = std::max(right, x);
        top = std::min(top, y);
        bottom = std::max(bottom, y);
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if (dx == 0 && dy == 0) continue;
            const bool edge = dx == 0 || dy == 0;
            if (edge && !active(x + dx, y + dy)) ++perimeter;
            if (!edge && connectivity == Connectivity::kFour) continue;
            if (!active(x + dx, y + dy)) continue;
            int& l = label[static_cast<size_t>(y + dy) * w + (x + dx)];
            if (l < 0) {
              l = id;
              stack.emplace_back(x + dx, y + dy);
            }
          }
        }
      }
      Component c;
      c.area = area;
      c.perimeter = perimeter;
      c.box = BoundingBox{left, top, right - left + 1, bottom - top + 1};
      c.centroid_x = static_cast<double>(sum_x) / area;
      c.centroid_y = static_cast<double>(sum_y) / area;
      out.push_back(c);
    }
  }
  return out;
}

// The labeler's components are the flood fill's, in the same order, percept for percept.
void ExpectSameComponents(const std::vector<Component>& got, const std::vector<Component>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].box, want[i].box) << "component " << i;
    EXPECT_EQ(got[i].area, want[i].area) << "component " << i;
    EXPECT_EQ(got[i].perimeter, want[i].perimeter) << "component " << i;
    EXPECT_EQ(got[i].centroid_x, want[i].centroid_x) << "component " << i;
    EXPECT_EQ(got[i].centroid_y, want[i].centroid_y) << "component " << i;
  }
}

TEST(ComponentLabeler, SameOrderAndPerceptsAsAFloodFillOnRandomFrames) {
  p2p::Rng rng(11);
  // Widths around byte, word and 512-pixel block boundaries; a background of walls and
  // noise; frames that differ from it by random rectangles, bars and flipped pixels.
  const int sizes[][2] = {{300, 200}, {64, 9}, {65, 17}, {511, 5}, {513, 4}, {7, 31}, {1, 40}};
  const double densities[] = {0.0, 0.002, 0.05, 0.4};
  ComponentLabeler labeler;  // one labeler for every frame: its buffers are reused
  for (const auto& size : sizes) {
    const int w = size[0];
    const int h = size[1];
    for (double density : densities) {
      for (int trial = 0; trial < 4; ++trial) {
        p2p::BitFrame background(w, h);
        FillRect(background, 0, 0, w, 2);
        FillRect(background, 0, h - 2, w, 2);
        for (int i = 0; i < w * h / 50; ++i) {
          background.Set(static_cast<int>(rng.UniformInt(w)), static_cast<int>(rng.UniformInt(h)),
                         true);
        }
        p2p::BitFrame frame = background;
        for (size_t i = 0; i < frame.pixel_count(); ++i) {
          if (rng.Bernoulli(density)) frame.Flip(i);
        }
        for (int r = 0; r < 6; ++r) {
          FillRect(frame, static_cast<int>(rng.UniformInt(w)), static_cast<int>(rng.UniformInt(h)),
                   1 + static_cast<int>(rng.UniformInt(12)),
                   1 + static_cast<int>(rng.UniformInt(40)));
        }
        for (Connectivity connectivity : {Connectivity::kEight, Connectivity::kFour}) {
          SCOPED_TRACE(::testing::Message() << w << "x" << h << " p=" << density << " connectivity "
                                            << static_cast<int>(connectivity));
          const std::vector<Component> want = FloodFill(frame, background, connectivity);
          const std::vector<Component>& got = labeler.Label(frame, background, connectivity);
          ASSERT_NO_FATAL_FAILURE(ExpectSameComponents(got, want));
          int active = 0;
          for (const Component& c : want) active += c.area;
          EXPECT_EQ(labeler.active_pixels(), active);
          // The min_area filter keeps the others in the same order.
          std::vector<Component> large;
          for (const Component& c : want) {
            if (c.area >= 3) large.push_back(c);
          }
          const std::vector<Component>& filtered =
              labeler.Label(frame, background, connectivity, 3);
          ASSERT_EQ(filtered.size(), large.size());
          for (size_t i = 0; i < large.size(); ++i) {
            EXPECT_EQ(filtered[i].box, large[i].box);
            EXPECT_EQ(filtered[i].area, large[i].area);
          }
        }
      }
    }
  }
}

// Rows that repeat the row above (a paddle's strip) are taken whole; a repeat broken by one
// pixel anywhere in the row, at either side of a word boundary, by a component touching the
// strip, or by noise, must leave the components those of the flood fill.
TEST(ComponentLabeler, RepeatedRowsBrokenAnywhereMatchAFloodFill) {
  p2p::Rng rng(5);
  const int widths[] = {300, 64, 65, 128, 129, 200, 7};
  ComponentLabeler labeler;
  for (const int w : widths) {
    const int h = 48;
    // Columns next to the words' boundaries, the row's ends and one inside.
    std::vector<int> columns = {0, w - 1, w / 2};
    for (int c = 63; c + 1 < w; c += 64) {
      columns.push_back(c);
      columns.push_back(c + 1);
    }
    for (const int column : columns) {
      for (int variant = 0; variant < 4; ++variant) {
        p2p::BitFrame background(w, h);
        FillRect(background, 0, 0, w, 2);
        FillRect(background, 0, h - 2, w, 2);
        p2p::BitFrame frame = background;
        // Strips of identical rows: bars across the frame's width and narrow ones.
        FillRect(frame, 0, 4, w, 10);
        FillRect(frame, std::max(0, column - 1), 16, std::min(3, w), 20);
        if (w > 10) FillRect(frame, w - 4, 16, 4, 20);
        const int row = 5 + static_cast<int>(rng.UniformInt(28));
        switch (variant) {
          case 0:  // one pixel flipped in a strip's row
            frame.Flip(static_cast<size_t>(row) * w + column);
            break;
          case 1:  // one pixel beside the narrow strip, joining it
            frame.Set(std::min(w - 1, column + 2), 20, true);
            break;
          case 2:  // a component touching the strip from below, off the strip's columns
            FillRect(frame, column, 36, std::min(5, w - column), 3);
            break;
          default:  // noise over the strips
            for (size_t i = 0; i < frame.pixel_count(); ++i) {
              if (rng.Bernoulli(0.01)) frame.Flip(i);
            }
            break;
        }
        for (Connectivity connectivity : {Connectivity::kEight, Connectivity::kFour}) {
          SCOPED_TRACE(::testing::Message()
                       << "width " << w << " column " << column << " variant " << variant
                       << " connectivity " << static_cast<int>(connectivity));
          const std::vector<Component> want = FloodFill(frame, background, connectivity);
          const std::vector<Component>& got = labeler.Label(frame, background, connectivity);
          ASSERT_NO_FATAL_FAILURE(ExpectSameComponents(got, want));
        }
      }
    }
  }
}

// The frames the agent labels: babbling play after a learning period, against the background
// it learned, on the default world and with pixel noise. The labeler's shortcuts (blocks that
// differ nowhere, rows that repeat the row above such as a paddle's) leave the components, their
// order and their percepts those of the flood fill.
TEST(ComponentLabeler, SameAsAFloodFillOnFramesOfPlay) {
  for (const double noise : {0.0, 0.001}) {
    pong::world::WorldConfig wc;
    wc.pixel_noise = noise;
    test_support::LocalLearning learned = test_support::LearnLocally(wc, 3);
    ASSERT_NE(learned.perceiver, nullptr);
    const p2p::BitFrame& background = learned.perceiver->background();
    pong::world::World& world = learned.world;
    p2p::Rng rng(4);
    Babbler babbler(wc.height, 0.125, 0.5);
    world.Reset();
    ComponentLabeler labeler;
    size_t components = 0;
    for (int i = 0; i < 600; ++i) {
      p2p::BitFrame frame;
      world.Render(frame);
      SCOPED_TRACE(::testing::Message() << "pixel_noise " << noise << " frame " << i);
      const std::vector<Component> want = FloodFill(frame, background, Connectivity::kEight);
      const std::vector<Component>& got = labeler.Label(frame, background);
      ASSERT_NO_FATAL_FAILURE(ExpectSameComponents(got, want));
      components += got.size();
      if (world.episode_over()) {
        world.Reset();
        babbler.BeginEpisode();
      } else {
        world.Step(babbler.Next(Babbler::TrackingActions(), rng));
      }
    }
    EXPECT_GE(components, 600u);  // the paddles and the puck were there to label
  }
}

}  // namespace
}  // namespace bootstrap::perception
