# The C++ client library of pong.v1, used by the agent and every tool. Its public headers
# expose no transport (ZeroMQ) and no imaging (OpenCV) type: client.h (Client, ClientOptions),
# batch.h, context.h, action.h, observation.h, frame_decoding.h, server_error.h, stream_subscriber.h,
# and for tools request_channel.h (raw requests). in_process_service.h and zmq_context.h are for
# in-process servers that offer themselves or bind in a client's context; connection.h,
# transport.h, zmq_transport.h, in_process_transport.h, batch_codec.h and wire_reader.h are
# internal.
add_library(pong_client
  batch_codec.cc
  client.cc
  connection.cc
  context.cc
  curve_socket.cc
  frame_decoding.cc
  in_process_transport.cc
  observation.cc
  request_channel.cc
  server_error.cc
  stream_subscriber.cc
  zmq_transport.cc)
add_library(pong::client ALIAS pong_client)
target_link_libraries(pong_client
  PUBLIC pong::protocol p2p::common
  PRIVATE pong::keys cppzmq PkgConfig::ZMQ fmt::fmt p2p::warnings)

add_subdirectory(python)
add_subdirectory(view)
add_subdirectory(conformance)
add_subdirectory(bench)
