# bootstrap::experiment: running the paper's evaluation (docs/experiments.md): the experiment's
# config and manifest, its trial specs and seeds, scheduling over worker threads, resumption,
# sharding and merging, the progress bar, and the perception survey of world variants. What
# becomes of the trials (trials.csv, summary.json, plots) is bootstrap::analysis. The trial runner is injected (the CLI wires
# runtime::RunTrial, tests use fakes).
add_library(bootstrap_experiment
  experiment_config.cc
  experiment_runner.cc
  experiment_summary.cc
  landmark_report.cc
  ground_truth_perceiver.cc
  iteration_summary.cc
  perception_survey.cc
  progress_bar.cc
  work_queue.cc)
add_library(bootstrap::experiment ALIAS bootstrap_experiment)
target_link_libraries(bootstrap_experiment
  PUBLIC bootstrap::analysis bootstrap::runtime p2p::common nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt Threads::Threads p2p::warnings)
