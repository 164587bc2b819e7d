# tests/common: unit tests of the header-only helpers (the pinned random streams, Status and
# Result, CHECK, the packed frame, the /proc reader, the annotated mutex), and the check that
# Clang's thread-safety analysis runs with the Clang build's flags.
add_executable(common_test
  bit_frame_test.cc
  check_test.cc
  mutex_test.cc
  process_stats_test.cc
  rng_test.cc
  status_test.cc)
target_link_libraries(common_test PRIVATE p2p::common Threads::Threads GTest::gtest_main
                      p2p::warnings)
gtest_discover_tests(common_test)

# The Clang used for the check: the build's compiler when it is Clang, else clang++-14 if
# installed (the test is skipped without one).
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(P2P_THREAD_SAFETY_CLANGXX ${CMAKE_CXX_COMPILER})
else()
  find_program(P2P_THREAD_SAFETY_CLANGXX NAMES clang++-14 clang++)
endif()
add_test(NAME ThreadSafety.AnalysisRuns
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_thread_safety.sh "${P2P_THREAD_SAFETY_CLANGXX}"
                 ${PROJECT_SOURCE_DIR} ${P2P_WARNINGS} ${P2P_CLANG_WARNINGS} -Werror)
set_tests_properties(ThreadSafety.AnalysisRuns PROPERTIES SKIP_RETURN_CODE 77)
