# The C++ client library of pong.v1, used by the agent and every tool, and beside it the other
# clients of the same protocol (python/, view/, conformance/).
#
#   include/pong/client/  the public headers, installed and included as <pong/client/...>:
#                         client.h (Client, ClientOptions), batch.h, context.h, action.h,
#                         observation.h, frame_decoding.h, server_error.h, stream_subscriber.h,
#                         and request_channel.h (raw requests, for tools). They expose no
#                         transport (ZeroMQ) and no imaging (OpenCV) type.
#   src/                  the implementation and its internal headers (the transports, the
#                         reply parser, the batch codec, the wire reader); never included from
#                         outside client/.
#   embedding/            the seam for an in-process server (embedded/, bench/): the service
#                         interface a Context offers and the ZeroMQ context behind it. Not
#                         installed.
#   flags/                the command-line side of CURVE keys for the tools (CLI11). Not
#                         installed.
add_library(pong_client
  src/batch_codec.cc
  src/client.cc
  src/connection.cc
  src/context.cc
  src/curve_socket.cc
  src/frame_cache.cc
  src/frame_decoding.cc
  src/in_process_transport.cc
  src/observation.cc
  src/request_channel.cc
  src/response_parser.cc
  src/server_error.cc
  src/stream_subscriber.cc
  src/zmq_transport.cc)
add_library(pong::client ALIAS pong_client)
target_include_directories(pong_client PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(pong_client
  PUBLIC pong::protocol p2p::common
  PRIVATE pong::keys cppzmq PkgConfig::ZMQ fmt::fmt p2p::warnings)

add_subdirectory(python)
add_subdirectory(view)
add_subdirectory(conformance)
