# pong.v1 messages: C++ (target pong::protocol) and Python (<build>/python/pong/v1/pong_pb2.py,
# used by client/python). Generated code lives in the build tree only.
set(P2P_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/pong/v1/pong.proto)
set(P2P_PROTO_CPP_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(P2P_PROTO_PY_OUT ${PROJECT_BINARY_DIR}/python)
file(MAKE_DIRECTORY ${P2P_PROTO_CPP_OUT} ${P2P_PROTO_PY_OUT})

add_custom_command(
  OUTPUT ${P2P_PROTO_CPP_OUT}/pong/v1/pong.pb.cc ${P2P_PROTO_CPP_OUT}/pong/v1/pong.pb.h
         ${P2P_PROTO_PY_OUT}/pong/v1/pong_pb2.py
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
          --cpp_out=${P2P_PROTO_CPP_OUT} --python_out=${P2P_PROTO_PY_OUT} ${P2P_PROTO}
  COMMAND ${CMAKE_COMMAND} -E touch ${P2P_PROTO_PY_OUT}/pong/__init__.py
          ${P2P_PROTO_PY_OUT}/pong/v1/__init__.py
  DEPENDS ${P2P_PROTO} protobuf::protoc
  COMMENT "Generating pong.v1 (C++ and Python)")

# The generated messages, and beside them the hand-written conversions the server and the
# client share: wire error codes to status codes (pong/v1/error_codes.h), wire actions to
# p2p::Action (pong/v1/action_codec.h).
add_library(pong_protocol ${P2P_PROTO_CPP_OUT}/pong/v1/pong.pb.cc pong/v1/action_codec.cc
            pong/v1/error_codes.cc)
add_library(pong::protocol ALIAS pong_protocol)
target_include_directories(pong_protocol SYSTEM PUBLIC $<BUILD_INTERFACE:${P2P_PROTO_CPP_OUT}>)
target_include_directories(pong_protocol PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(pong_protocol PUBLIC protobuf::libprotobuf p2p::common PRIVATE p2p::warnings)
set_source_files_properties(${P2P_PROTO_CPP_OUT}/pong/v1/pong.pb.cc PROPERTIES COMPILE_OPTIONS -w)

# pong.telemetry.v1, what bootstrap-agent --telemetry publishes (telemetry/v1/telemetry.proto):
# C++ (target pong::telemetry_protocol) and Python (<build>/python/pong/telemetry/v1/).
set(P2P_TELEMETRY_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/pong/telemetry/v1/telemetry.proto)
add_custom_command(
  OUTPUT ${P2P_PROTO_CPP_OUT}/pong/telemetry/v1/telemetry.pb.cc
         ${P2P_PROTO_CPP_OUT}/pong/telemetry/v1/telemetry.pb.h
         ${P2P_PROTO_PY_OUT}/pong/telemetry/v1/telemetry_pb2.py
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
          --cpp_out=${P2P_PROTO_CPP_OUT} --python_out=${P2P_PROTO_PY_OUT} ${P2P_TELEMETRY_PROTO}
  COMMAND ${CMAKE_COMMAND} -E touch ${P2P_PROTO_PY_OUT}/pong/telemetry/__init__.py
          ${P2P_PROTO_PY_OUT}/pong/telemetry/v1/__init__.py
  DEPENDS ${P2P_TELEMETRY_PROTO} protobuf::protoc
  COMMENT "Generating pong.telemetry.v1 (C++ and Python)")
add_library(pong_telemetry_protocol ${P2P_PROTO_CPP_OUT}/pong/telemetry/v1/telemetry.pb.cc)
add_library(pong::telemetry_protocol ALIAS pong_telemetry_protocol)
target_include_directories(pong_telemetry_protocol SYSTEM PUBLIC
                           $<BUILD_INTERFACE:${P2P_PROTO_CPP_OUT}>)
target_link_libraries(pong_telemetry_protocol PUBLIC protobuf::libprotobuf)
set_source_files_properties(${P2P_PROTO_CPP_OUT}/pong/telemetry/v1/telemetry.pb.cc PROPERTIES
                            COMPILE_OPTIONS -w)
