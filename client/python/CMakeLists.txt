# client/python: the pong_client Python package. The build copies it next to the generated
# pong.v1 messages in <build>/python, so PYTHONPATH=<build>/python makes `import pong_client`
# work, and builds its compiled part (native/: the ROW_RUNS and ROW_DELTA decoders and the
# Batch reply reader) into it. Runs on Debian's /usr/bin/python3 (python3-zmq, python3-protobuf,
# python3-numpy).
set(P2P_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Debian's Python (python3-zmq, python3-protobuf, python3-numpy, python3-pytest)")
set(P2P_PYTHON_SOURCES __init__.py _native.py batch_builder.py client.py datasets.py env.py
                       env_base.py errors.py frame_cache.py frames.py obs_type.py
                       observation_batch.py row_runs.py server_process.py spaces.py vector_env.py
                       world_group.py)
set(P2P_PYTHON_OUT ${PROJECT_BINARY_DIR}/python/pong_client)
set(P2P_PYTHON_COPIES)
foreach(source IN LISTS P2P_PYTHON_SOURCES)
  add_custom_command(
    OUTPUT ${P2P_PYTHON_OUT}/${source}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/pong_client/${source}
            ${P2P_PYTHON_OUT}/${source}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pong_client/${source}
    COMMENT "Copying pong_client/${source}")
  list(APPEND P2P_PYTHON_COPIES ${P2P_PYTHON_OUT}/${source})
endforeach()

add_custom_target(pong_client_python ALL DEPENDS ${P2P_PYTHON_COPIES})

# libpong_client_native.so: the ROW_RUNS and ROW_DELTA decoders and the Batch reply reader with
# a C ABI, which pong_client/_native.py loads with ctypes from the package's folder (numpy and
# pong_pb2 serve when it is absent). Python loads it into an uninstrumented interpreter, so it is built
# without the sanitizer and fuzzer flags that the sanitize and fuzz trees put on every target
# (cmake/PongSanitize.cmake): an instrumented library would not load there.
add_library(pong_client_native MODULE native/batch_reply.cc native/row_delta.cc
                                      native/row_runs_decoder.cc)
target_include_directories(pong_client_native PRIVATE ${PROJECT_SOURCE_DIR})
# The Batch reply reader takes pong.v1's field numbers from the generated header, and links no
# protobuf.
target_include_directories(pong_client_native SYSTEM PRIVATE
                           $<TARGET_PROPERTY:pong_protocol,INTERFACE_INCLUDE_DIRECTORIES>)
add_dependencies(pong_client_native pong_protocol)
target_link_libraries(pong_client_native PRIVATE p2p::warnings)
set_target_properties(pong_client_native PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${P2P_PYTHON_OUT} CXX_VISIBILITY_PRESET hidden
  COMPILE_OPTIONS "" LINK_OPTIONS "")
add_dependencies(pong_client_python pong_client_native)
# pong_pb2.py is generated with the C++ protocol sources (proto/CMakeLists.txt).
add_dependencies(pong_client_python pong_protocol)

# `cmake --build <build> --target python_step_rate`: the Python client's step rate against the
# C++ client's (pong-step-rate), side by side on a fresh server, with the ratio.
add_custom_target(python_step_rate
  COMMAND ${P2P_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bench/step_rate.py
          --build ${PROJECT_BINARY_DIR}
  DEPENDS pong_client_python pong-server pong-step-rate
  USES_TERMINAL
  COMMENT "Python vs C++ client step rate")

# `cmake --build <build> --target python_vector_rate`: PongVectorEnv's world-steps/s against
# the C++ client's at the same K (bench/vector_rate.py), with the ratio.
add_custom_target(python_vector_rate
  COMMAND ${P2P_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bench/vector_rate.py
          --build ${PROJECT_BINARY_DIR}
  DEPENDS pong_client_python pong-server pong-step-rate
  USES_TERMINAL
  COMMENT "PongVectorEnv vs C++ client world-steps/s")
