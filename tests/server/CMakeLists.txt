# The networked suites run twice, against pong-servers of 1 and of 2 threads: the test names
# end in .threads1 or .threads2, and PONG_SERVER_THREADS sets pong-server's --threads default.
function(pong_server_tests target timeout)
  foreach(threads 1 2)
    gtest_discover_tests(${target} TEST_SUFFIX ".threads${threads}" DISCOVERY_TIMEOUT 30
                         PROPERTIES TIMEOUT ${timeout} ENVIRONMENT PONG_SERVER_THREADS=${threads})
  endforeach()
endfunction()

add_executable(server_net_test server_net_test.cc)
target_link_libraries(server_net_test PRIVATE pong::client pong::conformance pong::test_support cppzmq
                      PkgConfig::ZMQ GTest::gtest_main p2p::warnings)
pong_server_tests(server_net_test 60)

add_executable(server_bench server_bench.cc)
target_link_libraries(server_bench PRIVATE pong::server pong::embedded_server pong::client cppzmq
                      PkgConfig::ZMQ benchmark::benchmark p2p::warnings)

# Drives a pong-server in batches without reading the frames, for measuring the server alone.
add_executable(batch_bench_client batch_bench_client.cc)
target_link_libraries(batch_bench_client PRIVATE pong::conformance CLI11::CLI11 cppzmq
                      PkgConfig::ZMQ p2p::warnings)

add_executable(embedded_server_test embedded_server_test.cc)
target_link_libraries(embedded_server_test PRIVATE pong::embedded_server pong::client
                      GTest::gtest_main p2p::warnings)
gtest_discover_tests(embedded_server_test)

add_executable(server_limits_test server_limits_test.cc)
target_link_libraries(server_limits_test PRIVATE pong::client pong::conformance pong::test_support cppzmq
                      PkgConfig::ZMQ GTest::gtest_main p2p::warnings)
pong_server_tests(server_limits_test 60)

add_executable(load_test load_test.cc)
target_link_libraries(load_test PRIVATE pong::client pong::conformance pong::test_support
                      GTest::gtest_main p2p::warnings)
target_compile_definitions(load_test PRIVATE PONG_LOAD_BINARY="$<TARGET_FILE:pong-load>")
add_dependencies(load_test pong-load)
pong_server_tests(load_test 60)

add_executable(server_batch_test server_batch_test.cc)
target_link_libraries(server_batch_test PRIVATE pong::client pong::test_support GTest::gmock GTest::gtest_main
                      p2p::warnings)
pong_server_tests(server_batch_test 60)

add_executable(row_delta_test row_delta_test.cc)
target_link_libraries(row_delta_test PRIVATE pong::client pong::conformance pong::test_support
                      cppzmq PkgConfig::ZMQ GTest::gmock GTest::gtest_main p2p::warnings)
pong_server_tests(row_delta_test 60)

add_executable(frame_codec_test frame_codec_test.cc)
target_link_libraries(frame_codec_test PRIVATE pong::server pong::client GTest::gtest_main
                      p2p::warnings)
gtest_discover_tests(frame_codec_test)

add_executable(server_security_test server_security_test.cc)
target_link_libraries(server_security_test PRIVATE pong::server pong::client pong::conformance
                      pong::keys pong::test_support GTest::gtest_main p2p::warnings)
pong_server_tests(server_security_test 120)

add_executable(connection_tracker_test connection_tracker_test.cc)
target_link_libraries(connection_tracker_test PRIVATE pong::server GTest::gtest_main p2p::warnings)
gtest_discover_tests(connection_tracker_test)

# A client process the disconnect tests kill.
add_executable(world_holder world_holder.cc)
target_link_libraries(world_holder PRIVATE pong::client CLI11::CLI11 p2p::warnings)

add_executable(server_disconnect_test server_disconnect_test.cc)
target_link_libraries(server_disconnect_test PRIVATE pong::client pong::conformance pong::test_support cppzmq
                      PkgConfig::ZMQ GTest::gtest_main p2p::warnings)
target_compile_definitions(server_disconnect_test
                           PRIVATE PONG_WORLD_HOLDER_BINARY="$<TARGET_FILE:world_holder>")
add_dependencies(server_disconnect_test world_holder)
pong_server_tests(server_disconnect_test 120)

add_executable(server_threads_test server_threads_test.cc)
target_link_libraries(server_threads_test PRIVATE pong::protocol pong::client pong::conformance
                      pong::test_support cppzmq PkgConfig::ZMQ GTest::gtest_main p2p::warnings)
target_compile_definitions(server_threads_test
                           PRIVATE PONG_CONFORMANCE_BINARY="$<TARGET_FILE:pong-conformance>")
add_dependencies(server_threads_test pong-conformance)
gtest_discover_tests(server_threads_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 240)

# Stopped clients (SIGSTOP): the heartbeat drops their connections and the grace reaps their
# worlds. The binary is also the stopped client (its own main), so it links gtest, not gtest_main.
add_executable(heartbeat_test heartbeat_test.cc)
target_link_libraries(heartbeat_test PRIVATE pong::client pong::test_support GTest::gtest
                      fmt::fmt p2p::warnings)
pong_server_tests(heartbeat_test 120)

add_executable(unread_replies_test unread_replies_test.cc)
target_link_libraries(unread_replies_test PRIVATE pong::client pong::test_support cppzmq
                      PkgConfig::ZMQ GTest::gtest_main p2p::warnings)
pong_server_tests(unread_replies_test 120)
