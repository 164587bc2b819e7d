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
      histograms_(static_cast<size_t>(features_.num_variables()),
                  RewardHistogram(config.landmarks.bin_width)) {}

LandmarkAgent::~LandmarkAgent() = default;

const DerivedVariables& LandmarkAgent::derived() const { return learner_->derived(); }
const SarsaLambda& LandmarkAgent::learner() const { return learner_->learner(); }
void LandmarkAgent::set_learning(bool learning) { learner_->set_learning(learning); }
bool LandmarkAgent::learning() const { return learner_->learning(); }

Action LandmarkAgent::BeginEpisode(std::span<const double> surface) {
  return learner_->BeginEpisode(surface);
}

std::optional<Action> LandmarkAgent::Step(double reward, std::span<const double> surface,
                                          EpisodeEnd end) {
  if (learner_->learning()) {
    // The values the step began with: derived() still holds the state the action was taken in.
    const std::span<const double> values = learner_->derived().values();
    for (size_t v = 0; v < values.size(); ++v) {
      if (std::isfinite(values[v])) histograms_[v].Add(values[v], reward > 0);
    }
  }
  const std::optional<Action> next = learner_->Step(reward, surface, end);
  if (end != EpisodeEnd::kContinuing && learner_->learning()) {
    ++episodes_;
    LearnLandmarks();
  }
  return next;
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
