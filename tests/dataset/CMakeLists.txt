# The dataset writer and reader (files round trip, corrupt and truncated files, a writer killed
# mid-episode), the replay check and the merge against the real pong-server; and the recording
# benchmark (overhead per step, bytes per episode).
add_executable(dataset_test dataset_test.cc)
target_link_libraries(dataset_test PRIVATE pong::dataset_tools pong::test_support fmt::fmt
                      GTest::gtest_main p2p::warnings)
gtest_discover_tests(dataset_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

add_executable(dataset_bench dataset_bench.cc)
target_link_libraries(dataset_bench PRIVATE pong::dataset benchmark::benchmark p2p::warnings)
