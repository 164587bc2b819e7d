#include "client/view/frame_image.h"

namespace pong::view {

void ToMat(p2p::BitFrameView frame, uint8_t on_value, cv::Mat& out) {
  out.create(frame.height(), frame.width(), CV_8UC1);
  const auto bytes = frame.bytes();
  for (int y = 0; y < frame.height(); ++y) {
    auto* row = out.ptr<uint8_t>(y);
    for (int x = 0; x < frame.width(); ++x) {
      const size_t i = static_cast<size_t>(y) * frame.width() + x;
      row[x] = ((bytes[i >> 3] >> (7 - (i & 7))) & 1) ? on_value : 0;
    }
  }
}

cv::Mat ToMat(p2p::BitFrameView frame, uint8_t on_value) {
  cv::Mat out;
  ToMat(frame, on_value, out);
  return out;
}

}  // namespace pong::view
