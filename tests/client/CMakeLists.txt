# client_test: the C++ client library, over the real pong-server binary where a server is
# needed (and a scripted socket where it must misbehave).
add_executable(client_test client_test.cc)
target_link_libraries(client_test PRIVATE pong::client pong::test_support cppzmq PkgConfig::ZMQ
                      GTest::gmock GTest::gtest_main p2p::warnings)
gtest_discover_tests(client_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

# response_parser_test: the client's reader of serialized replies (an internal part).
add_executable(response_parser_test response_parser_test.cc)
target_link_libraries(response_parser_test PRIVATE pong::client protobuf::libprotobuf
                      GTest::gtest_main p2p::warnings)
gtest_discover_tests(response_parser_test)

# frame_delta_test: ROW_DELTA frames applied to their base, and the client's frame cache (an
# internal part), without a server.
add_executable(frame_delta_test frame_delta_test.cc)
target_link_libraries(frame_delta_test PRIVATE pong::client GTest::gtest_main p2p::warnings)
gtest_discover_tests(frame_delta_test)

# row_delta_net_test: ROW_DELTA worlds of the real pong-server binary against packed ones.
add_executable(row_delta_net_test row_delta_net_test.cc)
target_link_libraries(row_delta_net_test PRIVATE pong::client pong::test_support GTest::gmock
                      GTest::gtest_main p2p::warnings)
gtest_discover_tests(row_delta_net_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

# transport_test: the client over both transports of the embedded server (direct calls in the
# process, a ZeroMQ socket on inproc://); transport_trial_test: agent trials over both.
add_executable(transport_test transport_test.cc)
target_link_libraries(transport_test PRIVATE pong::client pong::embedded_server GTest::gmock GTest::gtest_main
                      p2p::warnings)
gtest_discover_tests(transport_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)
add_executable(transport_trial_test transport_trial_test.cc)
target_link_libraries(transport_trial_test PRIVATE bootstrap::runtime pong::embedded_server
                      GTest::gtest_main p2p::warnings)
gtest_discover_tests(transport_trial_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
