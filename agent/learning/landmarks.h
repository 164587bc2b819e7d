#pragma once

// Landmarks learned from experience (docs/agent.md, "Learned landmarks"): besides the natural
// landmark 0 of every derived variable, distinguished values across which the agent's actions
// have different effects on its return, found by a statistical test on the agent's own steps
// (after U-Tree's split test, McCallum: split where the returns of the agent's actions differ,
// and Mugan and Kuipers' QLAP landmarks, the paper's [21]). A value across which only the
// return's level changes, the same for every action, is no landmark: over the additive
// features of a linear Q it would shift all three actions' values alike and change no choice.
//
// Qualitative values over sorted landmarks L_0 < ... < L_(k-1): as QSIM's, each landmark is a
// point value and each gap between two an interval value, 2k + 1 in all, indexed in order:
//   0: v < L_0 - tol,  2i + 1: |v - L_i| <= tol,  2i + 2: L_i + tol < v < L_(i+1) - tol,
//   2k: v > L_(k-1) + tol.
// With the single landmark 0 these are [-], [0], [+] at indices 0, 1, 2 (qualitative.h).
//
// Pure and deterministic: no clock, no randomness, ordered containers only. Not thread-safe.

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include "agent/core/action.h"
#include "agent/learning/active_features.h"
#include "pong/common/status.h"

namespace bootstrap::learning {

struct LandmarkConfig {
  // Half-width of a landmark's point value, px (or px per step), >= 0: as
  // QualitativeConfig::tolerance, a quarter pixel.
  double tolerance = 0.25;
  // Width of the value bins the steps are counted in, px, > 2 * tolerance. The candidate
  // landmarks are the bins' edges, the multiples of it (0 among them).
  double bin_width = 1.0;
  // Learned landmarks per variable besides 0, >= 0.
  int max_learned = 4;
  // A split needs at least this many rewarded steps within the interval it splits, >= 1.
  int min_events = 5;
  // ... and at least this many steps on each side of the candidate, >= 1.
  int min_steps_per_side = 50;
  // The test's level, family-wise over a variable's candidates (Bonferroni), in (0, 1).
  double significance = 1e-3;

  p2p::Status Validate() const;
};

// The index (above) of `value`'s qualitative value among the values that `landmarks` (sorted
// ascending, at least one, more than 2 * tolerance apart) make. `value` must not be NaN.
int QualitativeIndex(std::span<const double> landmarks, double value, double tolerance);

// The upper tail of the chi-squared distribution with `df` (1 or 2, CHECKed) degrees of
// freedom at `x` >= 0: erfc(sqrt(x / 2)) and exp(-x / 2).
double ChiSquaredTail(double x, int df);

// The steps of one action on one side of a cut: how many, and the sum and the sum of squares
// of their returns.
struct ReturnMoments {
  int64_t steps = 0;
  double sum = 0;
  double sum_squares = 0;

  void Add(double ret) {
    ++steps;
    sum += ret;
    sum_squares += ret * ret;
  }
  ReturnMoments& operator+=(const ReturnMoments& o) {
    steps += o.steps;
    sum += o.sum;
    sum_squares += o.sum_squares;
    return *this;
  }
};
using ActionMoments = std::array<ReturnMoments, kNumActions>;  // by ActionIndex

// The test of the action's effect across a cut: whether the difference of the mean return
// above and below the cut is the same for every action (the null: a shift of the level alone),
// i.e. the interaction of side and action in a two-way layout of the returns. With, for each
// action j seen on both sides, the difference of its means D_j = mean_above - mean_below and
// its weight h_j = n_below n_above / (n_below + n_above), the interaction's sum of squares is
// sum_j h_j (D_j - D)^2 around their weighted mean D; divided by the pooled within-cell
// variance it is chi-squared with (actions seen on both sides) - 1 degrees of freedom
// (the unbalanced two-way layout's Wald statistic; its steps are many, so no F correction).
// `inflation` >= 1 is the factor by which correlated steps inflate a cell mean's variance
// over independent ones (1: independent); the statistic is divided by it.
struct ActionEffectTest {
  double statistic = 0;  // +infinity when the cells have no variance but the D_j differ
  int df = 0;            // 0: fewer than two actions on both sides, nothing to test
  double p = 1;
};
ActionEffectTest TestActionEffect(const ActionMoments& below, const ActionMoments& above,
                                  double inflation = 1);

// The variance inflation of a mean of consecutive discounted returns, `gamma` in [0, 1)
// (CHECKed): G_t = r_t + gamma G_(t+1) makes successive returns an AR(1) sequence with
// coefficient gamma, whose mean's variance is (1 + gamma) / (1 - gamma) times that of as many
// independent ones (19 at gamma 0.9: about one independent step in 19).
double ReturnInflation(double gamma);

// A landmark a test accepted: its value, the test, and the counts on each side within the
// interval it splits (steps, and rewarded steps).
struct LandmarkSplit {
  double landmark = 0;
  double statistic = 0;
  int df = 0;
  double p = 1;           // the test's p-value of this cut
  double p_adjusted = 1;  // p times the candidates tested (Bonferroni), at most 1
  int64_t steps_below = 0;
  int64_t events_below = 0;
  int64_t steps_above = 0;
  int64_t events_above = 0;

  friend bool operator==(const LandmarkSplit&, const LandmarkSplit&) = default;
};

// One variable's steps by value bin and action: for the steps that began with the value in
// the bin and took the action, their count, the sum and sum of squares of their returns, and
// how many were rewarded (reward > 0). Bin b holds [b * w, (b + 1) * w).
class ReturnHistogram {
 public:
  // `bin_width` > 0 and `inflation` >= 1 (CHECKed): the returns' variance inflation that
  // every test of this histogram divides its statistic by (ReturnInflation; 1 for
  // independent steps).
  ReturnHistogram(double bin_width, double inflation);

  // Counts one step; `value` and `ret` must be finite (CHECKed). Allocates only for a bin
  // not seen yet.
  void Add(double value, Action action, double ret, bool rewarded);
  int64_t steps() const { return steps_; }
  int64_t events() const { return events_; }

  // The candidate cut, among the bin edges strictly inside one of the open intervals that
  // `landmarks` (sorted, at least one, each a bin edge) leave, with the smallest p-value of
  // TestActionEffect, counting only the steps within that interval; candidates need
  // `min_steps_per_side` steps on each side and `min_events` rewarded steps in the interval.
  // nullopt when no candidate's adjusted p-value (times the number of candidates tested) is
  // below `config.significance`. Ties go to the larger statistic, then the smaller value.
  std::optional<LandmarkSplit> BestSplit(std::span<const double> landmarks,
                                         const LandmarkConfig& config) const;

 private:
  struct Counts {
    ActionMoments actions;
    int64_t events = 0;
  };
  double bin_width_;
  double inflation_;
  std::map<int64_t, Counts> bins_;  // ordered: the scan and its ties are deterministic
  int64_t steps_ = 0;
  int64_t events_ = 0;
};

// The features of variables with landmarks: variable v owns the block of
// values_per_variable() = 2 * (1 + max_learned) + 1 features starting at
// v * values_per_variable(), of which the first 2k + 1 are its qualitative values (above) while
// it has k landmarks; in a state one feature per variable is active, none for a NaN value.
// Every variable starts with the landmark 0 alone, so the active features of a variable are
// exactly QualitativeFeatureSet's [-], [0], [+] until it learns a landmark.
class LandmarkFeatureSet {
 public:
  // `num_variables` >= 0; `config` must be valid (CHECKed).
  LandmarkFeatureSet(int num_variables, const LandmarkConfig& config);

  int num_variables() const { return static_cast<int>(landmarks_.size()); }
  int values_per_variable() const { return values_per_variable_; }
  int num_features() const { return num_variables() * values_per_variable_; }
  const LandmarkConfig& config() const { return config_; }

  // `variable`'s landmarks, sorted ascending (0 among them).
  std::span<const double> landmarks(int variable) const;
  // Whether `variable` may learn another landmark.
  bool has_room(int variable) const;
  int FeatureIndex(int variable, int value_index) const {
    return variable * values_per_variable_ + value_index;
  }

  // A buffer able to hold any state's active features (one per variable).
  ActiveFeatures MakeBuffer() const { return ActiveFeatures(num_variables()); }
  // Fills `out` with the active features of `values` (aligned with the variables, CHECKed).
  void Compute(std::span<const double> values, ActiveFeatures& out) const;

  // Inserts `landmark` into `variable`'s landmarks (room left and more than 2 * tolerance from
  // every landmark present: CHECKed). Returns the value index of the interval it splits, as it
  // was before: that interval becomes three values (below, the landmark, above) at the same
  // index and the two after it, and every later value moves up by two.
  int AddLandmark(int variable, double landmark);

 private:
  LandmarkConfig config_;
  int values_per_variable_;
  std::vector<std::vector<double>> landmarks_;
};

}  // namespace bootstrap::learning
