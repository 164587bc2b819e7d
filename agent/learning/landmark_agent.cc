#include "agent/learning/landmark_agent.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <utility>

#include "agent/learning/linear_sarsa_agent.h"
#include "pong/common/check.h"

namespace bootstrap::learning {

// The Sarsa(lambda) learner over the landmark features.
class LandmarkAgent::Learner final : public LinearSarsaAgent {
 public:
  Learner(std::vector<std::string> surface_names, uint64_t seed, const SarsaConfig& sarsa,
          const LandmarkFeatureSet& features)
      : LinearSarsaAgent(std::move(surface_names), features.num_features(),
                         features.num_variables(), sarsa, seed),
        features_(features) {}

  std::vector<std::string> VariablesInUse() const override { return derived().names(); }

 private:
  void ComputeFeatures(std::span<const double> /*surface*/, ActiveFeatures& active) override {
    features_.Compute(derived().values(), active);
  }

  const LandmarkFeatureSet& features_;
};

namespace {

int NumDerived(const std::vector<std::string>& surface_names) {
  return DerivedVariables(surface_names).size();
}

}  // namespace

LandmarkAgent::LandmarkAgent(std::vector<std::string> surface_names, uint64_t seed,
                             LandmarkAgentConfig config)
    : features_(NumDerived(surface_names), config.landmarks),
      learner_(std::make_unique<Learner>(std::move(surface_names), seed, config.sarsa, features_)),
      gamma_(config.sarsa.gamma),
      histograms_(static_cast<size_t>(features_.num_variables()),
                  ReturnHistogram(config.landmarks.bin_width, ReturnInflation(config.sarsa.gamma))),
      state_(features_.MakeBuffer()) {}

LandmarkAgent::~LandmarkAgent() = default;

const DerivedVariables& LandmarkAgent::derived() const { return learner_->derived(); }
const SarsaLambda& LandmarkAgent::learner() const { return learner_->learner(); }
void LandmarkAgent::set_learning(bool learning) { learner_->set_learning(learning); }
bool LandmarkAgent::learning() const { return learner_->learning(); }

Action LandmarkAgent::BeginEpisode(std::span<const double> surface) {
  episode_values_.clear();
  episode_actions_.clear();
  episode_rewards_.clear();
  episode_values_of_action_.clear();
  action_ = learner_->BeginEpisode(surface);
  return action_;
}

std::optional<Action> LandmarkAgent::Step(double reward, std::span<const double> surface,
                                          EpisodeEnd end) {
  const bool learning = learner_->learning();
  if (learning) {
    // The values the step began with: derived() still holds the state the action was taken in.
    const std::span<const double> values = learner_->derived().values();
    episode_values_.insert(episode_values_.end(), values.begin(), values.end());
    episode_actions_.push_back(action_);
    episode_rewards_.push_back(reward);
    features_.Compute(values, state_);
    episode_values_of_action_.push_back(
        learner_->learner().Values(state_)[static_cast<size_t>(ActionIndex(action_))]);
  }
  const std::optional<Action> next = learner_->Step(reward, surface, end);
  if (next) action_ = *next;
  if (end != EpisodeEnd::kContinuing && learning) {
    double tail = 0;  // a terminal state has no future
    if (end == EpisodeEnd::kTruncated) {
      features_.Compute(learner_->derived().values(), state_);
      const ActionValues q = learner_->learner().Values(state_);
      tail = *std::max_element(q.begin(), q.end());
    }
    CountEpisode(tail);
    ++episodes_;
    LearnLandmarks();
  }
  return next;
}

void LandmarkAgent::CountEpisode(double tail) {
  const size_t n = histograms_.size();
  double ret = tail;
  for (size_t t = episode_actions_.size(); t-- > 0;) {
    ret = episode_rewards_[t] + gamma_ * ret;
    // What the representation does not explain of the return: the features the split would
    // add could take up only this.
    const double residual = ret - episode_values_of_action_[t];
    for (size_t v = 0; v < n; ++v) {
      const double value = episode_values_[t * n + v];
      if (std::isfinite(value)) {
        histograms_[v].Add(value, episode_actions_[t], residual, episode_rewards_[t] > 0);
      }
    }
  }
}

void LandmarkAgent::LearnLandmarks() {
  SarsaLambda& sarsa = learner_->learner();
  for (int v = 0; v < features_.num_variables(); ++v) {
    if (!features_.has_room(v)) continue;
    const auto split =
        histograms_[static_cast<size_t>(v)].BestSplit(features_.landmarks(v), features_.config());
    if (!split) continue;
    const int old_values = 2 * static_cast<int>(features_.landmarks(v).size()) + 1;
    const int j = features_.AddLandmark(v, split->landmark);
    // The values above the split interval move up by two; the interval's three successors
    // (below, the landmark, above) start from its weights raised to at least 0, the value every
    // feature starts a trial with (docs/agent.md, "Learned landmarks").
    for (int index = old_values - 1; index > j; --index) {
      for (int a = 0; a < kNumActions; ++a) {
        const Action action = ActionFromIndex(a);
        sarsa.set_weight(features_.FeatureIndex(v, index + 2), action,
                         sarsa.weight(features_.FeatureIndex(v, index), action));
      }
    }
    for (int a = 0; a < kNumActions; ++a) {
      const Action action = ActionFromIndex(a);
      const double w = std::max(0.0, sarsa.weight(features_.FeatureIndex(v, j), action));
      sarsa.set_weight(features_.FeatureIndex(v, j), action, w);
      sarsa.set_weight(features_.FeatureIndex(v, j + 1), action, w);
      sarsa.set_weight(features_.FeatureIndex(v, j + 2), action, w);
    }
    learned_.push_back({episodes_, derived().names()[static_cast<size_t>(v)], *split});
  }
}

std::vector<std::string> LandmarkAgent::VariablesInUse() const {
  std::vector<std::string> names;
  names.reserve(static_cast<size_t>(features_.num_variables()));
  for (int v = 0; v < features_.num_variables(); ++v) {
    names.push_back(
        LandmarkName(derived().names()[static_cast<size_t>(v)], features_.landmarks(v)));
  }
  return names;
}

std::string LandmarkName(const std::string& name, std::span<const double> landmarks) {
  if (landmarks.size() == 1 && landmarks[0] == 0) return name;
  std::string out = name + " {";
  for (size_t i = 0; i < landmarks.size(); ++i) {
    std::array<char, 32> text{};
    const auto [end, ec] = std::to_chars(text.data(), text.data() + text.size(), landmarks[i]);
    P2P_CHECK(ec == std::errc());
    if (i > 0) out += ' ';
    out.append(text.data(), end);
  }
  return out + "}";
}

}  // namespace bootstrap::learning
