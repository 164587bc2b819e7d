#pragma once

// A frame as an OpenCV image, for showing and recording it (pong-view) and for comparing with
// OpenCV's own image algorithms (tests).

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "pong/common/bit_frame.h"

namespace pong::view {

// Writes `frame` into `out` as a height x width CV_8UC1 matrix of 0 (off) and `on_value` (on),
// reusing out's buffer when it already has that size and type.
void ToMat(p2p::BitFrameView frame, uint8_t on_value, cv::Mat& out);

// The same into a new matrix.
cv::Mat ToMat(p2p::BitFrameView frame, uint8_t on_value = 255);

}  // namespace pong::view
