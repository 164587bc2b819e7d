# The metrics registry's text format and the /metrics endpoint: scraped over real sockets and
# parsed with Debian's python3-prometheus-client (test_metrics.py), bad requests included.
add_executable(pong-metrics-demo metrics_demo.cc)
target_link_libraries(pong-metrics-demo PRIVATE pong::metrics fmt::fmt p2p::warnings)

add_executable(metrics_test metrics_test.cc)
target_link_libraries(metrics_test PRIVATE pong::metrics GTest::gtest_main p2p::warnings)
gtest_discover_tests(metrics_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

add_test(NAME python_metrics
         COMMAND ${P2P_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_metrics.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_metrics PROPERTIES TIMEOUT 300 ENVIRONMENT
                     "PONG_METRICS_DEMO=$<TARGET_FILE:pong-metrics-demo>;BOOTSTRAP_AGENT=$<TARGET_FILE:bootstrap-agent>;PONG_SERVER=$<TARGET_FILE:pong-server>;PONG_KEYGEN=$<TARGET_FILE:pong-keygen>;PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
