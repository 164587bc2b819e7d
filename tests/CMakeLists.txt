# One GoogleTest binary per module; networked tests start the real pong-server binary.
include(GoogleTest)
add_subdirectory(support)
add_subdirectory(world)
add_subdirectory(server)
add_subdirectory(perception)
add_subdirectory(learning)
add_subdirectory(experiment)
add_subdirectory(python)
