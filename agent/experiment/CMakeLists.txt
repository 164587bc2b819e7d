# bootstrap experiment: the paper's evaluation (SPEC section 4): scheduling, seeding,
# persistence, statistics, sharding, merging and plotting of many trials. The trial runner
# is injected (the CLI wires runtime::RunTrial, tests use fakes); only the trial types
# (TrialSpec, EpisodeRecord) come from bootstrap::runtime.

# The gnuplot templates are compiled in, so the binary draws its figures from anywhere.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/plots/curves.gp P2P_CURVES_GP)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/plots/bars.gp P2P_BARS_GP)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/plots/curves.gp ${CMAKE_CURRENT_SOURCE_DIR}/plots/bars.gp)
configure_file(plot_scripts.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/gen/agent/experiment/plot_scripts.h @ONLY)

add_library(bootstrap_experiment
  atomic_file.cc
  experiment_config.cc
  experiment_runner.cc
  plots.cc
  progress_bar.cc
  statistics.cc
  summary.cc
  trial_table.cc)
add_library(bootstrap::experiment ALIAS bootstrap_experiment)
target_include_directories(bootstrap_experiment PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(bootstrap_experiment
  PUBLIC p2p::common bootstrap::runtime nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt Threads::Threads p2p::warnings)
