# protocol_test: the hand-written part of pong::protocol (wire error codes <-> status codes,
# wire actions <-> p2p::Action).
add_executable(protocol_test action_codec_test.cc error_codes_test.cc)
target_link_libraries(protocol_test PRIVATE pong::protocol GTest::gtest_main p2p::warnings)
gtest_discover_tests(protocol_test)
