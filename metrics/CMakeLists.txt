# metrics/: a process's metrics in Prometheus' text exposition format 0.0.4 (registry.h) and
# the HTTP endpoint that serves them on a thread of its own (metrics_server.h, Boost.Beast);
# the JSON log lines of the long-running programs (json_log.h). Uses common/ alone.
add_library(pong_metrics registry.cc metrics_server.cc json_log.cc)
add_library(pong::metrics ALIAS pong_metrics)
target_link_libraries(pong_metrics
  PUBLIC p2p::common
  PRIVATE Boost::boost Threads::Threads fmt::fmt spdlog::spdlog p2p::warnings)
