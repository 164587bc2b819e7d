# libFuzzer targets (-DPONG_FUZZ=ON, cmake/PongSanitize.cmake), each with its seed corpus in
# corpus/<target without _fuzzer> (and its dictionary, <target without _fuzzer>.dict, where it
# has one); scripts/sanitize.sh runs each for a fixed time. Run one:
#   build-fuzz/tests/fuzz/world_service_fuzzer -max_total_time=60 NEW_DIR tests/fuzz/corpus/world_service
function(pong_fuzz_target name)
  add_executable(${name} ${name}.cc)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN} p2p::warnings)
endfunction()

pong_fuzz_target(world_service_fuzzer pong::server pong::client)
pong_fuzz_target(client_reply_fuzzer pong::client)
pong_fuzz_target(perception_fuzzer bootstrap::perception)
# The Python client's compiled parts, built here from their sources with the instrumentation
# (their own target, libpong_client_native.so, is built without it for Python to load).
pong_fuzz_target(python_row_runs_fuzzer pong::client)
target_sources(python_row_runs_fuzzer
               PRIVATE ${PROJECT_SOURCE_DIR}/client/python/native/row_runs_decoder.cc)
pong_fuzz_target(python_row_delta_fuzzer pong::client)
target_sources(python_row_delta_fuzzer
               PRIVATE ${PROJECT_SOURCE_DIR}/client/python/native/row_delta.cc
                       ${PROJECT_SOURCE_DIR}/client/python/native/row_runs_decoder.cc)
pong_fuzz_target(python_batch_reply_fuzzer pong::protocol)
target_sources(python_batch_reply_fuzzer
               PRIVATE ${PROJECT_SOURCE_DIR}/client/python/native/batch_reply.cc)
# pong-web's command parser, from its source (the gateway around it is not needed).
pong_fuzz_target(viewer_command_fuzzer p2p::common nlohmann_json::nlohmann_json fmt::fmt)
target_sources(viewer_command_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/web/viewer_command.cc)

# Records the seed corpus from a session with the real pong-server (corpus_recorder.cc).
if(TARGET pong::test_support)
  add_executable(fuzz-corpus-recorder corpus_recorder.cc)
  target_link_libraries(fuzz-corpus-recorder PRIVATE pong::client pong::test_support
                        p2p::warnings)
endif()
