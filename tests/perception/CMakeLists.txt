# perception_test: unit tests on hand-made frames and the learning period on frames rendered
# in-process (tests may link pong::world; the agent may not). perception_net_test: the same
# claims over the real pong-server. perception_bench: per-frame cost (not a ctest test).
add_library(perception_test_support STATIC local_learning.cc)
target_link_libraries(perception_test_support
  PUBLIC bootstrap::perception pong::world PRIVATE p2p::warnings)

add_executable(perception_test
  babbler_test.cc
  change_detector_test.cc
  clear_blocks_test.cc
  background_model_test.cc
  components_test.cc
  contact_split_test.cc
  learning_period_test.cc
  object_discovery_test.cc
  small_field_test.cc
  tracker_test.cc)
target_link_libraries(perception_test
  PRIVATE perception_test_support GTest::gtest_main p2p::warnings)
# Where the viewer is built (OpenCV found, client/view), the labeler is compared with OpenCV's.
if(TARGET pong::view)
  find_package(OpenCV REQUIRED COMPONENTS imgproc)
  target_link_libraries(perception_test PRIVATE pong::view opencv_imgproc)
  target_compile_definitions(perception_test PRIVATE P2P_WITH_OPENCV=1)
endif()
gtest_discover_tests(perception_test NO_PRETTY_VALUES)

add_executable(perception_bench perception_bench.cc)
target_link_libraries(perception_bench
  PRIVATE perception_test_support benchmark::benchmark p2p::warnings)

add_executable(perception_net_test perception_net_test.cc)
target_link_libraries(perception_net_test
  PRIVATE bootstrap::perception bootstrap::runtime pong::test_support GTest::gtest_main
          p2p::warnings)
gtest_discover_tests(perception_net_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

add_executable(contact_tracking_net_test contact_tracking_net_test.cc)
target_link_libraries(contact_tracking_net_test
  PRIVATE bootstrap::perception bootstrap::runtime pong::test_support GTest::gtest_main
          p2p::warnings)
gtest_discover_tests(contact_tracking_net_test NO_PRETTY_VALUES DISCOVERY_TIMEOUT 30
                     PROPERTIES TIMEOUT 240)

add_executable(world_changes_net_test world_changes_net_test.cc)
target_link_libraries(world_changes_net_test
  PRIVATE bootstrap::perception bootstrap::runtime pong::test_support GTest::gtest_main
          p2p::warnings)
gtest_discover_tests(world_changes_net_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 240)

add_executable(iteration_net_test iteration_net_test.cc)
target_link_libraries(iteration_net_test
  PRIVATE bootstrap::perception bootstrap::runtime pong::test_support GTest::gtest_main
          p2p::warnings)
gtest_discover_tests(iteration_net_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 240)
