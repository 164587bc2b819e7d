# tests/runtime: trials of every agent kind (bootstrap::runtime) against the real pong-server:
# learning, refinement, determinism, weights files and errors; trials interleaved on one
# connection (InterleavedTrialWorker) against the same trials run lock-step; trials whose
# server is killed or stopped (what a loss is, ServerFailover, a step rerun by
# RunWithFailover, the worker's reruns); the landmark learner on the centre-band world.
add_executable(runtime_net_test runtime_net_test.cc interleaved_trial_worker_test.cc
               landmark_net_test.cc server_loss_test.cc)
target_link_libraries(runtime_net_test PRIVATE bootstrap::runtime bootstrap::experiment
                      pong::test_support
                      GTest::gtest_main fmt::fmt p2p::warnings)
gtest_discover_tests(runtime_net_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
