# bootstrap::perception: from binary frames to trackers and surface variables. It sees a world
# only through the agent's PixelWorld port (frames in, actions out): it links no transport, no
# world and no image library, and never reads ground truth (tests/isolation checks this).
add_library(bootstrap_perception
  babbler.cc
  change_detector.cc
  background_model.cc
  clear_blocks.cc
  components.cc
  contact_split.cc
  learned_perceiver.cc
  learning_period.cc
  object_discovery.cc
  object_model.cc
  perception_config.cc
  tracker.cc
  tracker_set.cc)
add_library(bootstrap::perception ALIAS bootstrap_perception)
target_link_libraries(bootstrap_perception
  PUBLIC bootstrap::core p2p::common
  PRIVATE p2p::warnings)
