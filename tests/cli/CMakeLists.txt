# tests/cli: the bootstrap-agent binary's command line: what a user is told about a bad flag;
# train with the agents beyond the paper and their events.
add_executable(cli_test flags_test.cc train_test.cc)
target_link_libraries(cli_test PRIVATE pong::test_support GTest::gtest_main nlohmann_json::nlohmann_json
                                       p2p::warnings)
target_compile_definitions(cli_test PRIVATE
                           BOOTSTRAP_AGENT_BINARY="$<TARGET_FILE:bootstrap-agent>")
add_dependencies(cli_test bootstrap-agent)
gtest_discover_tests(cli_test)

# frames_test: --frames on the embedded server and on the real pong-server binary.
add_executable(frames_test frames_test.cc)
target_link_libraries(frames_test PRIVATE bootstrap::server_pool pong::test_support GTest::gtest_main
                                          p2p::warnings)
target_compile_definitions(frames_test PRIVATE
                           BOOTSTRAP_AGENT_BINARY="$<TARGET_FILE:bootstrap-agent>")
add_dependencies(frames_test bootstrap-agent)
gtest_discover_tests(frames_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
