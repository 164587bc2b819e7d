# tests/learning: unit tests of bootstrap::learning (hermetic) and the learning-step benchmark.
add_executable(learning_test learning_test.cc landmark_test.cc refinement_test.cc variable_test.cc
                             weight_transfer_test.cc
                             allocation_counter.cc)
target_link_libraries(learning_test PRIVATE bootstrap::learning GTest::gtest_main
                      p2p::warnings)
gtest_discover_tests(learning_test)

add_executable(learning_bench learning_bench.cc)
target_link_libraries(learning_bench PRIVATE bootstrap::learning benchmark::benchmark
                      p2p::warnings)
