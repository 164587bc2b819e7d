# The world: pure simulation, no transport (never includes zmq or protobuf).
add_library(pong_world world/world_config.cc world/world.cc)
add_library(pong::world ALIAS pong_world)
target_link_libraries(pong_world PUBLIC p2p::common PRIVATE fmt::fmt p2p::warnings)
