# bootstrap::telemetry - what a trial perceives, published over ZeroMQ (pong.telemetry.v1,
# docs/protocol.md "Agent telemetry") for `bootstrap-agent --telemetry` and pong-web. Outside
# perception and learning, which stay pure: the runtime hands a trial's episodes the stand-ins
# of trial_telemetry.h when telemetry or a recording (perceived_frame.h's FrameSink) is on, and
# nothing changes when both are off.
add_library(bootstrap_telemetry telemetry_publisher.cc trial_telemetry.cc)
add_library(bootstrap::telemetry ALIAS bootstrap_telemetry)
target_link_libraries(bootstrap_telemetry
  PUBLIC bootstrap::perception bootstrap::learning bootstrap::core pong::client pong::telemetry_protocol p2p::common
  PRIVATE cppzmq PkgConfig::ZMQ fmt::fmt p2p::warnings)
