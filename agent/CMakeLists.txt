# The bootstrapping agent. Perception and learning see a world only through the agent core's
# PixelWorld port; the runtime adapts a pong-server world to it over pong::client; none of the
# agent's libraries links pong::world or pong::server. Only the CLI's server pool links
# pong::embedded_server, for the in-process server it starts when no --server is given (the
# composition root is agent/cli).
add_subdirectory(core)
add_subdirectory(perception)
add_subdirectory(learning)
add_subdirectory(telemetry)
add_subdirectory(runtime)
add_subdirectory(analysis)
add_subdirectory(experiment)
add_subdirectory(cli)
