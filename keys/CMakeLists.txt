# CURVE key files (Z85 text) shared by pong-server and every client, and pong-keygen.
add_library(pong_keys curve_key.cc)
add_library(pong::keys ALIAS pong_keys)
target_link_libraries(pong_keys PUBLIC p2p::common PRIVATE PkgConfig::ZMQ fmt::fmt p2p::warnings)

add_executable(pong-keygen keygen_main.cc)
target_link_libraries(pong-keygen PRIVATE pong::keys CLI11::CLI11 fmt::fmt p2p::warnings)
