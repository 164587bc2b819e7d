# The world: pure simulation, no transport (never includes zmq or protobuf).
add_library(pong_world world/world_config.cc world/world.cc)
add_library(pong::world ALIAS pong_world)
target_link_libraries(pong_world PUBLIC p2p::common PRIVATE fmt::fmt p2p::warnings)

# The service (no sockets) and its ZeroMQ transport.
add_library(pong_server_lib codec.cc world_ids.cc world_registry.cc world_service.cc local_endpoint.cc zap_handler.cc
            socket_monitor.cc connection_tracker.cc connection_watch.cc job.cc reply_queues.cc shard_thread.cc
            shard_dispatch.cc request_metrics.cc stats_log.cc tick_timer.cc xpub_sink.cc ready_file.cc server.cc)
add_library(pong::server ALIAS pong_server_lib)
target_link_libraries(pong_server_lib
  PUBLIC pong::world pong::protocol p2p::common
  PRIVATE cppzmq PkgConfig::ZMQ spdlog::spdlog fmt::fmt p2p::warnings)

add_executable(pong-server main.cc server_metrics.cc)
target_link_libraries(pong-server PRIVATE pong::server pong::keys pong::metrics cppzmq PkgConfig::ZMQ
                      CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json p2p::warnings)
target_compile_definitions(pong-server PRIVATE P2P_VERSION="${PROJECT_VERSION}")
