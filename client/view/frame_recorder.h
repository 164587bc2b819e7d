#pragma once

// FrameRecorder: writes a sequence of frames to disk for pong-view --record.
//
// Two formats, chosen by the path: "*.avi" is a Motion-JPEG AVI video (OpenCV's built-in
// writer, no codec libraries needed); any other path is a folder (created if missing) of
// lossless grayscale PNGs frame_000000.png, frame_000001.png, ... with pixels 0 (off) and
// 255 (on), one pixel per frame pixel. Move-only; not thread-safe.

#include <memory>
#include <string>

#include <opencv2/core/mat.hpp>
#include <opencv2/videoio.hpp>

#include "pong/common/bit_frame.h"
#include "pong/common/status.h"

namespace pong::view {

class FrameRecorder {
 public:
  // Prepares to record width x height frames at `path`; `fps` is the video's frame rate
  // (AVI only). kInvalidArgument when the folder or video cannot be created.
  static p2p::Result<FrameRecorder> Open(const std::string& path, int width, int height,
                                         double fps);

  FrameRecorder(FrameRecorder&&) noexcept = default;
  FrameRecorder& operator=(FrameRecorder&&) noexcept = default;
  ~FrameRecorder();

  // Appends one frame (of the size given to Open). kInvalidArgument on a size mismatch or a
  // failed write.
  p2p::Status Add(p2p::BitFrameView frame);
  // Finishes the file (the video's index); later Adds fail. Also done by the destructor.
  void Close();

  int frames() const { return frames_; }
  bool is_video() const { return video_ != nullptr; }

 private:
  FrameRecorder() = default;

  std::string path_;
  int width_ = 0;
  int height_ = 0;
  int frames_ = 0;
  std::unique_ptr<cv::VideoWriter> video_;  // null for a PNG folder
  cv::Mat gray_;                            // reused 8-bit image of the current frame
  cv::Mat bgr_;                             // reused colour copy for the video writer
};

}  // namespace pong::view
