# bootstrap::runtime - a trial (trial.h): a fresh world, perception's learning period, then
# the episodes of one agent kind over the client; the workers that run an experiment job's
# trials, one at a time or interleaved on fibers (Boost.Context) with one batch per tick, and
# the failover that reruns a lost server's trials on a server that answers (server_failover.h).
# Links the client, never the world.
find_package(Boost 1.74 REQUIRED COMPONENTS context)
add_library(bootstrap_runtime
  agent_factory.cc
  client_world.cc
  interleaved_trial_worker.cc
  iterating_trial.cc
  server_failover.cc
  tick_executor.cc
  trial.cc
  trial_worker.cc
  world_channel.cc
  world_overrides.cc)
add_library(bootstrap::runtime ALIAS bootstrap_runtime)
target_link_libraries(bootstrap_runtime
  PUBLIC bootstrap::learning bootstrap::perception bootstrap::telemetry pong::client p2p::common
  PRIVATE Boost::context fmt::fmt p2p::warnings)
