# tests/learning: unit tests of bootstrap::learning (hermetic), the networked trial tests of
# bootstrap::runtime against the real pong-server, and the learning-step benchmark.
add_executable(learning_test learning_test.cc)
target_link_libraries(learning_test PRIVATE bootstrap::learning GTest::gtest_main
                      p2p::warnings)
gtest_discover_tests(learning_test)

add_executable(learning_bench learning_bench.cc)
target_link_libraries(learning_bench PRIVATE bootstrap::learning benchmark::benchmark
                      p2p::warnings)
