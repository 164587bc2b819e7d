# client/view: pong-view, the spectator and recorder, over the C++ client's StreamSubscriber.
add_library(pong_view ascii_frame.cc frame_image.cc frame_recorder.cc)
add_library(pong::view ALIAS pong_view)
target_link_libraries(pong_view
  PUBLIC p2p::common opencv_core opencv_videoio
  PRIVATE opencv_imgcodecs opencv_imgproc fmt::fmt p2p::warnings)

add_executable(pong-view view_main.cc)
target_link_libraries(pong-view PRIVATE pong::view pong::client opencv_highgui opencv_imgproc
                      CLI11::CLI11 fmt::fmt p2p::warnings)
