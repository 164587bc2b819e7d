# client/conformance: the pong.v1 conformance suite (pong-conformance), written on raw
# ZeroMQ + protobuf so it shares no code with the C++ client; and pong-replay, a C++-client
# tool that dumps the frames and rewards of a seeded action script (the Python tests compare
# it with pong_client byte for byte).
add_library(pong_conformance conformance_suite.cc latency_histogram.cc wire_connection.cc)
add_library(pong::conformance ALIAS pong_conformance)
target_link_libraries(pong_conformance
  PUBLIC pong::protocol p2p::common cppzmq PkgConfig::ZMQ
  PRIVATE fmt::fmt p2p::warnings)

add_executable(pong-conformance conformance_main.cc)
target_link_libraries(pong-conformance PRIVATE pong::conformance pong::keys CLI11::CLI11 fmt::fmt
                      p2p::warnings)

add_executable(pong-replay replay_main.cc)
target_link_libraries(pong-replay PRIVATE pong::client CLI11::CLI11 fmt::fmt p2p::warnings)
