add_executable(server_net_test server_net_test.cc)
target_link_libraries(server_net_test PRIVATE pong::client pong::test_support cppzmq
                      PkgConfig::ZMQ GTest::gtest_main p2p::warnings)
gtest_discover_tests(server_net_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

add_executable(server_bench server_bench.cc)
target_link_libraries(server_bench PRIVATE pong::server pong::embedded_server pong::client cppzmq
                      PkgConfig::ZMQ benchmark::benchmark p2p::warnings)

add_executable(embedded_server_test embedded_server_test.cc)
target_link_libraries(embedded_server_test PRIVATE pong::embedded_server pong::client
                      GTest::gtest_main p2p::warnings)
gtest_discover_tests(embedded_server_test)

add_executable(server_limits_test server_limits_test.cc)
target_link_libraries(server_limits_test PRIVATE pong::client pong::test_support cppzmq
                      PkgConfig::ZMQ GTest::gtest_main p2p::warnings)
gtest_discover_tests(server_limits_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

add_executable(load_test load_test.cc)
target_link_libraries(load_test PRIVATE pong::client pong::test_support GTest::gtest_main
                      p2p::warnings)
target_compile_definitions(load_test PRIVATE PONG_LOAD_BINARY="$<TARGET_FILE:pong-load>")
add_dependencies(load_test pong-load)
gtest_discover_tests(load_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

add_executable(server_batch_test server_batch_test.cc)
target_link_libraries(server_batch_test PRIVATE pong::client pong::test_support GTest::gtest_main
                      p2p::warnings)
gtest_discover_tests(server_batch_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

add_executable(frame_codec_test frame_codec_test.cc)
target_link_libraries(frame_codec_test PRIVATE pong::server pong::client GTest::gtest_main
                      p2p::warnings)
gtest_discover_tests(frame_codec_test)

add_executable(server_security_test server_security_test.cc)
target_link_libraries(server_security_test PRIVATE pong::server pong::client pong::keys
                      pong::test_support GTest::gtest_main p2p::warnings)
gtest_discover_tests(server_security_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
