# The C++ client library of pong.v1, used by the agent and every tool.
add_library(pong_client client.cc)
add_library(pong::client ALIAS pong_client)
target_link_libraries(pong_client
  PUBLIC pong::protocol p2p::common opencv_core
  PRIVATE cppzmq PkgConfig::ZMQ fmt::fmt p2p::warnings)

add_subdirectory(python)
add_subdirectory(view)
add_subdirectory(conformance)
