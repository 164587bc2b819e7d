# tests/analysis: bootstrap::analysis alone (statistics against published values, the trial
# table's format, summary.json from hand-computable rows, the plots' data and scripts);
# nothing of the runner or runtime.
add_executable(analysis_test
  plots_test.cc
  statistics_test.cc
  summary_test.cc
  trial_table_test.cc)
target_link_libraries(analysis_test PRIVATE bootstrap::analysis GTest::gtest_main p2p::warnings)
gtest_discover_tests(analysis_test)
