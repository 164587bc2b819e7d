# client/view: pong-view, the spectator and recorder, over the C++ client's StreamSubscriber.
# The one part that images frames, so the one that needs OpenCV: without it (or with
# -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON) the rest of the tree builds and pong-view does not.
find_package(OpenCV COMPONENTS core imgproc imgcodecs videoio highgui)
if(NOT OpenCV_FOUND)
  message(STATUS "OpenCV not found: pong-view (client/view) is not built, installed or tested "
                 "(Debian: apt-get install libopencv-dev)")
  return()
endif()

add_library(pong_view ascii_frame.cc frame_image.cc frame_recorder.cc)
add_library(pong::view ALIAS pong_view)
target_link_libraries(pong_view
  PUBLIC p2p::common opencv_core opencv_videoio
  PRIVATE opencv_imgcodecs opencv_imgproc fmt::fmt p2p::warnings)

add_executable(pong-view view_main.cc)
target_link_libraries(pong-view PRIVATE pong::view pong::client pong::metrics opencv_highgui
                      opencv_imgproc CLI11::CLI11 fmt::fmt p2p::warnings)
