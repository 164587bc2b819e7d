# One GoogleTest binary per module; networked tests start the real pong-server binary.
include(GoogleTest)
# Each binary's tests are listed when ctest runs, not when it is built: a build never runs the
# test binaries (a sanitized binary on a loaded machine can take longer to list its tests than
# gtest_discover_tests allows), and ctest lists them on a machine that is otherwise idle.
set(CMAKE_GTEST_DISCOVER_TESTS_DISCOVERY_MODE PRE_TEST)
add_subdirectory(support)
add_subdirectory(world)
add_subdirectory(protocol)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(perception)
add_subdirectory(learning)
add_subdirectory(runtime)
add_subdirectory(analysis)
add_subdirectory(dataset)
add_subdirectory(metrics)
add_subdirectory(experiment)
add_subdirectory(python)
add_subdirectory(bench)
add_subdirectory(isolation)
