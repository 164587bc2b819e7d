# tests/experiment: scheduling, persistence, resumption, sharding and plots of
# bootstrap::experiment over deterministic fake trial functions; small end-to-end runs of the
# real interleaved trial workers over an embedded pong-server and a real pong-server process
# (the same results whatever the trials per connection, jobs and transport); the
# bootstrap-agent binary finishing an experiment whose server is killed or stopped mid-run,
# during the trials or robustness's perception survey.
add_executable(experiment_test
  experiment_runner_test.cc
  experiment_end_to_end_test.cc
  experiment_server_loss_test.cc
  interleaved_experiment_test.cc
  experiment_settings_test.cc
  experiment_landmarks_test.cc
  iteration_experiment_test.cc
  progress_bar_test.cc)
target_link_libraries(experiment_test PRIVATE bootstrap::experiment bootstrap::runtime
                      bootstrap::server_pool pong::test_support GTest::gtest_main fmt::fmt
                      p2p::warnings)
target_compile_definitions(experiment_test PRIVATE
                           BOOTSTRAP_AGENT_BINARY="$<TARGET_FILE:bootstrap-agent>")
add_dependencies(experiment_test bootstrap-agent)
gtest_discover_tests(experiment_test NO_PRETTY_VALUES PROPERTIES TIMEOUT 300)
