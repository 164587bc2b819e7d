# tests/experiment: scheduling, persistence, resumption, sharding and plots of
# bootstrap::experiment over deterministic fake trial functions, and one small end-to-end run
# of the real trial runner over an embedded pong-server.
add_executable(experiment_test
  experiment_runner_test.cc
  experiment_end_to_end_test.cc
  experiment_settings_test.cc)
target_link_libraries(experiment_test PRIVATE bootstrap::experiment bootstrap::runtime
                      bootstrap::server_pool GTest::gtest_main p2p::warnings)
gtest_discover_tests(experiment_test)
