# tests/web: pong-web in a real headless Chromium (Selenium) against the real pong-server, and
# the gateway's parts in GoogleTest. Screenshots are kept in <build>/tests/web/artifacts.
add_executable(web_test web_test.cc)
target_link_libraries(web_test PRIVATE pong::web pong::client fmt::fmt GTest::gtest_main p2p::warnings)
gtest_discover_tests(web_test)

# web_page, web_telemetry, web_experiment, web_play, web_tls, web_truth and web_clip: in the
# browser; web_gateway: the gateway's bounds over plain sockets.
foreach(suite page gateway telemetry experiment play tls truth clip)
  add_test(NAME web_${suite}
           COMMAND ${P2P_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_web_${suite}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(web_${suite} PROPERTIES TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;PONG_SERVER=$<TARGET_FILE:pong-server>;PONG_WEB=$<TARGET_FILE:pong-web>;PONG_KEYGEN=$<TARGET_FILE:pong-keygen>;BOOTSTRAP_AGENT=$<TARGET_FILE:bootstrap-agent>;PONG_WEB_ARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/artifacts")
endforeach()
