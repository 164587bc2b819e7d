# bootstrap::runtime - a trial (trial.h): a fresh world, perception's learning period, then
# the episodes of one agent kind over the client. Links the client, never the world.
add_library(bootstrap_runtime
  agent_factory.cc
  client_world.cc
  trial.cc)
add_library(bootstrap::runtime ALIAS bootstrap_runtime)
target_link_libraries(bootstrap_runtime
  PUBLIC bootstrap::learning bootstrap::perception pong::client p2p::common
  PRIVATE p2p::warnings)
