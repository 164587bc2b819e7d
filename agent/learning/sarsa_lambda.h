#pragma once

// Linear gradient-descent Sarsa(lambda) over binary features x actions (paper Fig. 3, after
// Sutton & Barto). One weight theta(i, a) per feature i and action a; the value of (s, a) is
// the sum of the weights of the features active in s:  Q(s, a) = sum_{i in F_s} theta(i, a).
//
// One step, exactly as Fig. 3 (its "delta-bar" read as delta):
//   for i in F_s:  e(i, a) += 1                       accumulating traces
//   delta = r - Q(s, a)                               with the weights before this step
//   if s' is not terminal:
//     a' = argmax_b Q(s', b)                          greedy, ties broken uniformly at random
//     delta += gamma * Q(s', a')
//   theta += alpha * delta * e
//   e *= gamma * lambda
//   s, a = s', a'
// - Trace type: accumulating (e += 1, as Fig. 3), not replacing. Traces are cleared at the
//   start of every episode; weights start at 0 (theta <- 0).
// - Terminal step (the puck left): no bootstrap, delta = r - Q(s, a).
// - Truncated step (the step cap): the last state is not terminal, so delta bootstraps from
//   it with its greedy action; the episode then ends without acting.
// - Greedy action selection with seeded random tie-breaking: the Rng is drawn only when two
//   or more actions share the maximum exactly, so a run is a function of the seed.
//
// Storage: theta and e are Eigen arrays of num_features rows x 3 action columns (up, down,
// steady), row-major, so one feature's three weights are contiguous:
// - Q(s, .) adds the rows of the active features one after another, in the order of `s`,
//   each elementwise over the actions: every Q(s, b) is summed in feature order, a fixed
//   order, never a reordering reduction.
// - The update runs over the traced rows only (the features with a trace this episode, kept
//   in a list sized once), one row expression each, weights and traces in one pass:
//   theta(i, :) += alpha * delta * e(i, :), then e(i, :) *= gamma * lambda. The entries of a
//   traced row whose action was never taken have e = 0 and get + alpha * delta * 0, which
//   leaves them unchanged while delta is finite (only a weight set to -0 would become +0).
// Allocation-free per step: the arrays are sized at construction and every per-step
// expression works in place or on fixed-size rows. Not thread-safe.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "agent/core/action.h"
#include "agent/learning/active_features.h"
#include "agent/learning/episode_end.h"
#include "pong/common/rng.h"
#include "pong/common/status.h"

namespace bootstrap::learning {

struct SarsaConfig {
  double alpha = 0.01;  // learning rate, > 0 (paper Fig. 3)
  double gamma = 0.9;   // discount factor, in [0, 1]
  double lambda = 0.9;  // trace decay, in [0, 1]

  p2p::Status Validate() const;
};

class SarsaLambda {
 public:
  // `num_features` > 0 features (indices [0, num_features)); `config` must be valid (CHECKed).
  SarsaLambda(int num_features, SarsaConfig config = {});

  int num_features() const { return num_features_; }
  const SarsaConfig& config() const { return config_; }

  // theta(feature, a) and e(feature, a); `feature` in [0, num_features()) (CHECKed).
  double weight(int feature, Action a) const { return weights_(Row(feature), ActionIndex(a)); }
  void set_weight(int feature, Action a, double w) { weights_(Row(feature), ActionIndex(a)) = w; }
  double trace(int feature, Action a) const { return traces_(Row(feature), ActionIndex(a)); }
  // Sets every weight to 0 (and clears the traces).
  void ResetWeights();

  // Q(s, b) for every action b of the state with active features `s`.
  ActionValues Values(const ActiveFeatures& s) const;
  // argmax_b Q(s, b), ties broken uniformly at random with `rng`. Does not learn.
  Action GreedyAction(const ActiveFeatures& s, p2p::Rng& rng) const;

  // Learning episode API. BeginEpisode clears the traces, remembers (s, a) with a greedy in
  // `s`, and returns a. Then, after acting with a and observing reward r and state s':
  // Step() for a continuing step (returns a'), Terminate() for a terminal one, Truncate()
  // when the episode is cut off at the cap in s'.
  Action BeginEpisode(const ActiveFeatures& s, p2p::Rng& rng);
  Action Step(double reward, const ActiveFeatures& next, p2p::Rng& rng);
  void Terminate(double reward);
  void Truncate(double reward, const ActiveFeatures& last, p2p::Rng& rng);
  // Step, Terminate or Truncate according to `end`; the next action, nullopt once over.
  std::optional<Action> Advance(double reward, const ActiveFeatures& next, EpisodeEnd end,
                                p2p::Rng& rng);

  // Weights file, text, one header line, one dimension line, then one line per feature with
  // the weights of up, down, steady, each printed with 17 significant digits (exact round
  // trip):
  //   p2p-sarsa-lambda-weights v1
  //   features <num_features> actions 3
  //   <theta(0,up)> <theta(0,down)> <theta(0,steady)>
  //   ...
  p2p::Status SaveWeights(const std::string& path) const;
  // Loads a file written by SaveWeights. Errors: kNotFound (cannot open), kDataLoss (not a
  // weights file, truncated or unparseable, with the line number), kInvalidArgument (its
  // number of features differs from this learner's). On error the weights are unchanged.
  p2p::Status LoadWeights(const std::string& path);

 private:
  // One row per feature, one column per action (ActionIndex order).
  using FeatureActionArray = Eigen::Array<double, Eigen::Dynamic, kNumActions, Eigen::RowMajor>;

  // `feature` as a row index, CHECKed to be in range.
  Eigen::Index Row(int feature) const;
  // argmax_b q[b], ties broken uniformly at random with `rng` (drawn only on a tie).
  Action Greedy(const ActionValues& q, p2p::Rng& rng) const;
  void AccumulateTraces();
  void Update(double delta);
  // Q(s, a) of the current state and action.
  double CurrentValue() const;

  int num_features_;
  SarsaConfig config_;
  FeatureActionArray weights_;  // theta
  FeatureActionArray traces_;   // e
  Eigen::ArrayXi traced_rows_;  // [0, num_traced_): the features with a trace this episode
  std::vector<unsigned char> is_traced_;  // per feature: is it in traced_rows_?
  int num_traced_ = 0;
  ActiveFeatures current_;           // F_s of the current state
  Action action_ = Action::kSteady;  // the action being taken in it
};

}  // namespace bootstrap::learning
