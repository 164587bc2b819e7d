#include "agent/learning/sarsa_lambda.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "pong/common/check.h"

namespace bootstrap::learning {
namespace {
constexpr char kWeightsHeader[] = "p2p-sarsa-lambda-weights v1";
}  // namespace

p2p::Status SarsaConfig::Validate() const {
  if (!(alpha > 0)) return p2p::InvalidArgument("Sarsa alpha must be > 0");
  if (!(gamma >= 0 && gamma <= 1)) return p2p::InvalidArgument("Sarsa gamma must be in [0, 1]");
  if (!(lambda >= 0 && lambda <= 1)) {
    return p2p::InvalidArgument("Sarsa lambda must be in [0, 1]");
  }
  return p2p::Status::Ok();
}

SarsaLambda::SarsaLambda(int num_features, SarsaConfig config)
    : num_features_(num_features),
      config_(config),
      weights_(FeatureActionArray::Zero(num_features, kNumActions)),
      traces_(FeatureActionArray::Zero(num_features, kNumActions)),
      traced_rows_(num_features),
      is_traced_(static_cast<size_t>(num_features), 0),
      current_(num_features) {
  P2P_CHECK(num_features > 0);
  P2P_CHECK(config_.Validate().ok());
}

Eigen::Index SarsaLambda::Row(int feature) const {
  P2P_CHECK(feature >= 0 && feature < num_features_);
  return feature;
}

void SarsaLambda::ResetWeights() {
  weights_.setZero();
  traces_.setZero();
  std::fill(is_traced_.begin(), is_traced_.end(), 0);
  num_traced_ = 0;
}

// current_ came in through Values(), which CHECKed its indices; here and in AccumulateTraces
// they index unchecked.
double SarsaLambda::CurrentValue() const {
  const int b = ActionIndex(action_);
  double q = 0;
  for (int i : current_.indices()) q += weights_(i, b);
  return q;
}

ActionValues SarsaLambda::Values(const ActiveFeatures& s) const {
  ActionValues q{};
  Eigen::Map<Eigen::Array<double, 1, kNumActions>> sum(q.data());
  for (int i : s.indices()) sum += weights_.row(Row(i));
  return q;
}

Action SarsaLambda::Greedy(const ActionValues& q, p2p::Rng& rng) const {
  double best = q[0];
  for (double v : q) best = v > best ? v : best;
  int ties[kNumActions];
  int num_ties = 0;
  for (int b = 0; b < kNumActions; ++b) {
    if (q[static_cast<size_t>(b)] == best) ties[num_ties++] = b;
  }
  if (num_ties == 1) return ActionFromIndex(ties[0]);
  return ActionFromIndex(ties[rng.UniformInt(static_cast<uint64_t>(num_ties))]);
}

Action SarsaLambda::GreedyAction(const ActiveFeatures& s, p2p::Rng& rng) const {
  return Greedy(Values(s), rng);
}

Action SarsaLambda::BeginEpisode(const ActiveFeatures& s, p2p::Rng& rng) {
  for (int i : traced_rows_.head(num_traced_)) {
    traces_.row(i).setZero();
    is_traced_[static_cast<size_t>(i)] = 0;
  }
  num_traced_ = 0;
  current_.CopyFrom(s);
  action_ = GreedyAction(s, rng);
  return action_;
}

void SarsaLambda::AccumulateTraces() {
  const int b = ActionIndex(action_);
  for (int i : current_.indices()) {
    traces_(i, b) += 1;
    if (!is_traced_[static_cast<size_t>(i)]) {
      is_traced_[static_cast<size_t>(i)] = 1;
      traced_rows_[num_traced_++] = i;
    }
  }
}

void SarsaLambda::Update(double delta) {
  const double step = config_.alpha * delta;
  const double decay = config_.gamma * config_.lambda;
  for (int i : traced_rows_.head(num_traced_)) {
    weights_.row(i) += step * traces_.row(i);
    traces_.row(i) *= decay;
  }
}

Action SarsaLambda::Step(double reward, const ActiveFeatures& next, p2p::Rng& rng) {
  AccumulateTraces();
  double delta = reward - CurrentValue();
  const ActionValues next_values = Values(next);
  const Action next_action = Greedy(next_values, rng);
  delta += config_.gamma * next_values[static_cast<size_t>(ActionIndex(next_action))];
  Update(delta);
  current_.CopyFrom(next);
  action_ = next_action;
  return next_action;
}

void SarsaLambda::Terminate(double reward) {
  AccumulateTraces();
  Update(reward - CurrentValue());
}

void SarsaLambda::Truncate(double reward, const ActiveFeatures& last, p2p::Rng& rng) {
  Step(reward, last, rng);
}

std::optional<Action> SarsaLambda::Advance(double reward, const ActiveFeatures& next,
                                           EpisodeEnd end, p2p::Rng& rng) {
  switch (end) {
    case EpisodeEnd::kContinuing:
      return Step(reward, next, rng);
    case EpisodeEnd::kTerminated:
      Terminate(reward);
      return std::nullopt;
    case EpisodeEnd::kTruncated:
      Truncate(reward, next, rng);
      return std::nullopt;
  }
  return std::nullopt;
}

p2p::Status SarsaLambda::SaveWeights(const std::string& path) const {
  std::ofstream out(path);
  if (!out) return p2p::NotFound("cannot open weights file '" + path + "' for writing");
  out << kWeightsHeader << "\n"
      << "features " << num_features_ << " actions " << kNumActions << "\n";
  char buf[32];
  for (int f = 0; f < num_features_; ++f) {
    for (int b = 0; b < kNumActions; ++b) {
      std::snprintf(buf, sizeof(buf), "%.17g", weights_(f, b));
      out << buf << (b + 1 < kNumActions ? " " : "\n");
    }
  }
  out.flush();
  if (!out) return p2p::Status(p2p::StatusCode::kDataLoss, "write to '" + path + "' failed");
  return p2p::Status::Ok();
}

p2p::Status SarsaLambda::LoadWeights(const std::string& path) {
  std::ifstream in(path);
  if (!in) return p2p::NotFound("cannot open weights file '" + path + "'");
  auto data_loss = [&](int line, const std::string& what) {
    return p2p::Status(p2p::StatusCode::kDataLoss,
                       "weights file '" + path + "' line " + std::to_string(line) + ": " + what);
  };
  std::string line;
  if (!std::getline(in, line) || line != kWeightsHeader) {
    return data_loss(1, "not a Sarsa(lambda) weights file (expected header '" +
                            std::string(kWeightsHeader) + "')");
  }
  std::string word_features, word_actions;
  int features = 0, actions = 0;
  if (!std::getline(in, line)) return data_loss(2, "missing dimension line");
  std::istringstream dims(line);
  if (!(dims >> word_features >> features >> word_actions >> actions) ||
      word_features != "features" || word_actions != "actions") {
    return data_loss(2, "expected 'features <n> actions 3'");
  }
  if (actions != kNumActions) {
    return data_loss(2, "expected " + std::to_string(kNumActions) + " actions, found " +
                            std::to_string(actions));
  }
  if (features != num_features_) {
    return p2p::InvalidArgument("weights file '" + path + "' has " + std::to_string(features) +
                                " features, this learner has " + std::to_string(num_features_));
  }
  FeatureActionArray loaded(features, kNumActions);
  for (int f = 0; f < features; ++f) {
    const int line_no = f + 3;
    if (!std::getline(in, line)) return data_loss(line_no, "file ends early");
    std::istringstream row(line);
    for (int b = 0; b < kNumActions; ++b) {
      if (!(row >> loaded(f, b))) {
        return data_loss(line_no, "expected " + std::to_string(kNumActions) + " numbers");
      }
    }
    std::string extra;
    if (row >> extra) return data_loss(line_no, "unexpected '" + extra + "'");
  }
  if (std::getline(in, line) && !line.empty()) {
    return data_loss(features + 3, "unexpected data after the last feature");
  }
  weights_ = std::move(loaded);
  return p2p::Status::Ok();
}

}  // namespace bootstrap::learning
