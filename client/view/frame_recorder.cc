#include "client/view/frame_recorder.h"

#include <fmt/format.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>

#include "client/view/frame_image.h"

namespace pong::view {

p2p::Result<FrameRecorder> FrameRecorder::Open(const std::string& path, int width, int height,
                                               double fps) {
  FrameRecorder recorder;
  recorder.path_ = path;
  recorder.width_ = width;
  recorder.height_ = height;
  if (std::filesystem::path(path).extension() == ".avi") {
    // OpenCV's own MJPEG muxer: available without FFmpeg/GStreamer, readable by every player.
    auto video = std::make_unique<cv::VideoWriter>(path, cv::CAP_OPENCV_MJPEG,
                                                   cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                                                   cv::Size(width, height), true);
    if (!video->isOpened()) {
      return p2p::InvalidArgument(fmt::format("cannot create the video {}", path));
    }
    recorder.video_ = std::move(video);
    return recorder;
  }
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec || !std::filesystem::is_directory(path)) {
    return p2p::InvalidArgument(fmt::format("cannot create the folder {}: {}", path,
                                            ec ? ec.message() : "not a directory"));
  }
  return recorder;
}

FrameRecorder::~FrameRecorder() { Close(); }

void FrameRecorder::Close() {
  if (video_) video_->release();
  width_ = 0;  // marks the recorder closed
}

p2p::Status FrameRecorder::Add(p2p::BitFrameView frame) {
  if (width_ == 0) return p2p::FailedPrecondition(fmt::format("recorder for {} is closed", path_));
  if (frame.width() != width_ || frame.height() != height_) {
    return p2p::InvalidArgument(fmt::format("frame is {} x {}, the recording {} x {}",
                                            frame.width(), frame.height(), width_, height_));
  }
  ToMat(frame, 255, gray_);
  if (video_) {
    cv::cvtColor(gray_, bgr_, cv::COLOR_GRAY2BGR);
    video_->write(bgr_);
  } else {
    const std::string file = fmt::format("{}/frame_{:06d}.png", path_, frames_);
    if (!cv::imwrite(file, gray_))
      return p2p::InvalidArgument(fmt::format("cannot write {}", file));
  }
  ++frames_;
  return p2p::Status::Ok();
}

}  // namespace pong::view
