# client_test: the C++ client library, over the real pong-server binary where a server is
# needed (and a scripted socket where it must misbehave).
add_executable(client_test client_test.cc)
target_link_libraries(client_test PRIVATE pong::client pong::test_support cppzmq PkgConfig::ZMQ
                      GTest::gtest_main p2p::warnings)
gtest_discover_tests(client_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)
