# bench/: pong-bench, the project's Step (C++ client, real pong-server and an in-process
# server) beside a bare ZeroMQ echo of the same payload sizes, measured in the same rounds.
add_library(pong_bench
  bare_driver.cc
  bench_keys.cc
  bench_report.cc
  bench_row.cc
  bench_runner.cc
  echo_server.cc
  in_process_server.cc
  process_cpu.cc
  round_trip_log.cc
  server_process.cc
  step_driver.cc)
add_library(pong::bench ALIAS pong_bench)
target_link_libraries(pong_bench
  PUBLIC pong::client pong::protocol p2p::common cppzmq PkgConfig::ZMQ
         nlohmann_json::nlohmann_json
  PRIVATE pong::server pong::embedded_server pong::keys fmt::fmt Threads::Threads p2p::warnings)

# The bare echo as a process of its own, for the tcp and ipc bare rows (--bare-server process).
add_executable(pong-bench-echo echo_main.cc)
target_link_libraries(pong-bench-echo PRIVATE pong::bench pong::server CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json p2p::warnings)

add_executable(pong-bench bench_main.cc)
target_link_libraries(pong-bench PRIVATE pong::bench CLI11::CLI11 fmt::fmt spdlog::spdlog
                      p2p::warnings)
target_compile_definitions(pong-bench PRIVATE PONG_SERVER_BINARY="$<TARGET_FILE:pong-server>"
                           PONG_BENCH_ECHO_BINARY="$<TARGET_FILE:pong-bench-echo>")
add_dependencies(pong-bench pong-server pong-bench-echo)

# One client's lock-step (or batched) step rate, and many clients at once: throughput, latency
# and crossed replies (pong-load speaks the wire through the conformance suite's connection).
add_executable(pong-step-rate step_rate_main.cc)
target_link_libraries(pong-step-rate PRIVATE pong::client p2p::common CLI11::CLI11 fmt::fmt
                      p2p::warnings)

add_executable(pong-load load_main.cc)
target_link_libraries(pong-load PRIVATE pong::conformance pong::client pong::keys p2p::common
                      CLI11::CLI11 fmt::fmt Threads::Threads p2p::warnings)
