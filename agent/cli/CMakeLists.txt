# bootstrap-agent: one source file per command. The server pool is the composition root: it
# alone links pong::embedded_server (an in-process pong-server for runs without --server); the
# agent's own libraries never link the server or the world.
add_library(bootstrap_server_pool server_pool.cc)
add_library(bootstrap::server_pool ALIAS bootstrap_server_pool)
target_link_libraries(bootstrap_server_pool
  PUBLIC pong::client
  PRIVATE pong::embedded_server p2p::warnings)

add_executable(bootstrap-agent
  dataset_recording.cc
  experiment_metrics.cc
  failover.cc
  main.cc
  perceive_command.cc
  train_command.cc
  experiment_command.cc
)
target_link_libraries(bootstrap-agent PRIVATE bootstrap::server_pool CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json spdlog::spdlog p2p::warnings)
target_link_libraries(bootstrap-agent PRIVATE bootstrap::experiment bootstrap::runtime
                      bootstrap::telemetry pong::dataset pong::dataset_tools pong::metrics)
target_compile_definitions(bootstrap-agent PRIVATE P2P_VERSION="${PROJECT_VERSION}")
