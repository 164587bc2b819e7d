# bootstrap::perception: from binary frames to trackers and surface variables (issue 3). It
# sees the world only through pong::client (frames in, actions out); it never links
# pong::world nor reads ground truth.
add_library(bootstrap_perception
  babbler.cc
  background_model.cc
  bootstrap.cc
  components.cc
  learned_perceiver.cc
  object_discovery.cc
  object_model.cc
  perception_config.cc
  perception_learner.cc
  tracker.cc
  tracker_set.cc)
add_library(bootstrap::perception ALIAS bootstrap_perception)
target_link_libraries(bootstrap_perception
  PUBLIC bootstrap::core p2p::common pong::client
  PRIVATE p2p::warnings)
