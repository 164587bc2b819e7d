# tests/learning: unit tests of bootstrap::learning (hermetic), the networked trial tests of
# bootstrap::runtime against the real pong-server, and the learning-step benchmark.
add_executable(learning_test learning_test.cc allocation_counter.cc)
target_link_libraries(learning_test PRIVATE bootstrap::learning GTest::gtest_main
                      p2p::warnings)
gtest_discover_tests(learning_test)

add_executable(learning_bench learning_bench.cc)
target_link_libraries(learning_bench PRIVATE bootstrap::learning benchmark::benchmark
                      p2p::warnings)

add_executable(runtime_net_test runtime_net_test.cc)
target_link_libraries(runtime_net_test PRIVATE bootstrap::runtime pong::test_support
                      GTest::gtest_main p2p::warnings)
gtest_discover_tests(runtime_net_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
