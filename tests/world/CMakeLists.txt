# tests/world: unit tests of the Pong world (physics, rendering, config, determinism, golden
# hash) and its Step+Render benchmark.
add_executable(world_test world_test.cc world_changes_test.cc)
target_link_libraries(world_test PRIVATE pong::world GTest::gtest_main p2p::warnings)
gtest_discover_tests(world_test)

add_executable(world_bench world_bench.cc)
target_link_libraries(world_bench PRIVATE pong::world benchmark::benchmark p2p::warnings)
