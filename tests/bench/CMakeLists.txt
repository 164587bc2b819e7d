# pong-bench's smoke test: a tiny run against the real pong-server, checked for a well-formed
# table and JSON (no timing assertions).
add_executable(pong_bench_test pong_bench_test.cc)
target_link_libraries(pong_bench_test PRIVATE pong::test_support nlohmann_json::nlohmann_json
                      GTest::gtest_main p2p::warnings)
target_compile_definitions(pong_bench_test PRIVATE
                           PONG_BENCH_BINARY="$<TARGET_FILE:pong-bench>")
add_dependencies(pong_bench_test pong-bench)
gtest_discover_tests(pong_bench_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 180)
