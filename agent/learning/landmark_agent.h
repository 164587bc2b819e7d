#pragma once

// LandmarkAgent: the qualitative agent (qualitative_agent.h) whose derived variables learn
// landmarks from experience besides their natural landmark 0 (landmarks.h; docs/agent.md,
// "Learned landmarks"). Per learning step it keeps, for every derived variable, the value the
// step began with, the action taken, Q(s, a) then, and whether the step was rewarded
// (reward > 0); at the episode's end it computes each step's discounted return (the agent's
// own gamma; a truncated episode's tail is the greedy value of its last state, as Sarsa
// bootstraps there) and counts the steps' residuals, return - Q(s, a), by value bin and
// action. After every learning episode it asks each variable's histogram for its most
// significant split of the action's effect on the residual (landmarks.h) and, when one passes
// the test, adds that landmark. The interval it splits becomes three qualitative
// values (below, the landmark, above) that start from the interval's weights raised to at
// least 0, the value every feature starts a trial with: where the agent had learned to avoid
// the interval, its new parts are worth exploring again (the split says the interval mixed
// two regimes of the actions' effects); elsewhere Q(s, a) is the same just after the split
// as before it. At most one landmark per variable per episode.
//
// Until a variable learns a landmark its features are the qualitative agent's [-], [0], [+];
// an agent that learns none acts exactly as QualitativeAgent with every variable enabled (the
// same seed gives the same actions). Features: docs/agent.md (values_per_variable() per
// variable, in variable order). Allocation-free per step once its episode buffers have
// reached the longest episode's length, but for a value bin first seen. Not thread-safe.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/learning/agent.h"
#include "agent/learning/derived_variables.h"
#include "agent/learning/landmarks.h"
#include "agent/learning/sarsa_lambda.h"

namespace bootstrap::learning {

struct LandmarkAgentConfig {
  SarsaConfig sarsa;         // alpha 0.01, gamma 0.9, lambda 0.9
  LandmarkConfig landmarks;  // the test and the feature layout
};

// A landmark the agent learned: after which learning episode (1-based), of which derived
// variable, and the test that accepted it.
struct LearnedLandmark {
  int after_episode = 0;
  std::string variable;
  LandmarkSplit split;

  friend bool operator==(const LearnedLandmark&, const LearnedLandmark&) = default;
};

class LandmarkAgent final : public Agent {
 public:
  // `surface_names`: perception's surface variables (at least 1, CHECKed); `seed` seeds the
  // tie-breaking Rng. `config` must be valid, with gamma below 1 (CHECKed).
  LandmarkAgent(std::vector<std::string> surface_names, uint64_t seed,
                LandmarkAgentConfig config = {});
  ~LandmarkAgent() override;
  LandmarkAgent(const LandmarkAgent&) = delete;
  LandmarkAgent& operator=(const LandmarkAgent&) = delete;

  Action BeginEpisode(std::span<const double> surface) override;
  std::optional<Action> Step(double reward, std::span<const double> surface,
                             EpisodeEnd end) override;
  // With learning off (evaluation) the agent neither learns weights nor counts steps.
  void set_learning(bool learning) override;
  bool learning() const override;

  // Every derived variable, in order; one with learned landmarks is followed by all of its
  // landmarks in braces, e.g. "y_l - y_p {-8 0 8}" (LandmarkName).
  std::vector<std::string> VariablesInUse() const override;

  const DerivedVariables& derived() const;
  const LandmarkFeatureSet& features() const { return features_; }
  const SarsaLambda& learner() const;
  // Every landmark learned so far, in the order learned.
  const std::vector<LearnedLandmark>& learned() const { return learned_; }

 private:
  class Learner;
  // Counts the episode's steps with their returns; `tail` is the value after its last step.
  void CountEpisode(double tail);
  void LearnLandmarks();

  LandmarkFeatureSet features_;
  std::unique_ptr<Learner> learner_;
  double gamma_;
  std::vector<ReturnHistogram> histograms_;  // one per derived variable
  std::vector<LearnedLandmark> learned_;
  int episodes_ = 0;  // learning episodes finished
  // The learning episode so far, step by step: the derived values each step began with
  // (step-major, one row per step), its action, its reward, and Q(s, a) of its state and
  // action when it was taken.
  std::vector<double> episode_values_;
  std::vector<Action> episode_actions_;
  std::vector<double> episode_rewards_;
  std::vector<double> episode_values_of_action_;
  Action action_ = Action::kSteady;  // the action being taken
  ActiveFeatures state_;             // the features of a state being counted
};

// "name" when `landmarks` is just {0}, else "name {l_0 l_1 ...}" with each landmark printed
// in the shortest form that reads back exactly.
std::string LandmarkName(const std::string& name, std::span<const double> landmarks);

}  // namespace bootstrap::learning
