# CURVE key files (Z85 text) shared by pong-server and every client (public header
# include/pong/keys/curve_key.h), and pong-keygen.
add_library(pong_keys curve_key.cc)
add_library(pong::keys ALIAS pong_keys)
target_include_directories(pong_keys PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(pong_keys PUBLIC p2p::common PRIVATE PkgConfig::ZMQ fmt::fmt p2p::warnings)

add_executable(pong-keygen keygen_main.cc)
target_link_libraries(pong-keygen PRIVATE pong::keys CLI11::CLI11 fmt::fmt p2p::warnings)
