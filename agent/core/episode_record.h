#pragma once

// What an episode achieved, and the record of one learning episode of a trial. Learning
// produces the stats (RunEpisode), the runtime adds the episode number and the variables in
// use, and the analysis tabulates and summarizes the records (trials.csv, summary.json)
// without knowing how they were produced. Plain values: copyable, comparable.

#include <string>
#include <vector>

namespace bootstrap {

// What one episode achieved.
struct EpisodeStats {
  int hits = 0;               // steps with a positive reward (each paddle hit gives +1), >= 0
  int steps = 0;              // actions taken, >= 0
  double episode_return = 0;  // undiscounted sum of rewards
  bool reached_cap = false;   // the episode was truncated at the step cap

  friend bool operator==(const EpisodeStats&, const EpisodeStats&) = default;
};

// One episode of a trial: a learning episode, or a refinement evaluation episode when
// RefinementConfig::evaluation_counts_as_episodes is set (by default they are not recorded).
struct EpisodeRecord : EpisodeStats {
  int episode = 0;                     // 1-based, within the trial
  std::vector<std::string> variables;  // the variables in use during the episode, in order

  friend bool operator==(const EpisodeRecord&, const EpisodeRecord&) = default;
};

}  // namespace bootstrap
