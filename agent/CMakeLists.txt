# The bootstrapping agent. Its libraries reach the world only through pong::client: none of
# them links pong::world. Only the bootstrap-agent executable links the server library, for
# the embedded (in-process) server it starts when no --server is given.
add_subdirectory(core)
add_subdirectory(perception)
add_subdirectory(learning)
add_subdirectory(runtime)
add_subdirectory(analysis)
add_subdirectory(experiment)
add_subdirectory(cli)
