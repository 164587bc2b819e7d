# bootstrap::analysis: what becomes of an experiment's trials: the trial table (trials.csv),
# its statistics (summary.json: means, confidence intervals, Welch's and paired t-tests, with
# Boost.Math's Student's t, header-only), the figures (gnuplot) and crash-safe file output. It
# knows episode records (bootstrap::core) and nothing of how they were produced: no runtime,
# client, learning or perception, so neither ZeroMQ, protobuf nor OpenCV (tests/isolation
# checks this).

# The gnuplot templates are compiled in, so the binary draws its figures from anywhere.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/plots/curves.gp P2P_CURVES_GP)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/plots/bars.gp P2P_BARS_GP)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/plots/curves.gp ${CMAKE_CURRENT_SOURCE_DIR}/plots/bars.gp)
configure_file(plot_scripts.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/gen/agent/analysis/plot_scripts.h @ONLY)

add_library(bootstrap_analysis
  atomic_file.cc
  plots.cc
  statistics.cc
  summary.cc
  trial_table.cc)
add_library(bootstrap::analysis ALIAS bootstrap_analysis)
target_include_directories(bootstrap_analysis PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(bootstrap_analysis
  PUBLIC bootstrap::core p2p::common nlohmann_json::nlohmann_json
  PRIVATE Boost::headers fmt::fmt p2p::warnings)
