#include "agent/learning/landmarks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "pong/common/check.h"

namespace bootstrap::learning {
namespace {

// One term O ln(O / E) of the G statistic; 0 for O = 0.
double Term(double observed, double expected) {
  return observed > 0 ? observed * std::log(observed / expected) : 0.0;
}

}  // namespace

p2p::Status LandmarkConfig::Validate() const {
  if (!(tolerance >= 0) || !std::isfinite(tolerance)) {
    return p2p::InvalidArgument("landmark tolerance must be finite and >= 0");
  }
  if (!(bin_width > 2 * tolerance) || !std::isfinite(bin_width)) {
    return p2p::InvalidArgument("landmark bin_width must be finite and > 2 * tolerance");
  }
  if (max_learned < 0) return p2p::InvalidArgument("landmark max_learned must be >= 0");
  if (min_events < 1) return p2p::InvalidArgument("landmark min_events must be >= 1");
  if (min_steps_per_side < 1) {
    return p2p::InvalidArgument("landmark min_steps_per_side must be >= 1");
  }
  if (!(significance > 0 && significance < 1)) {
    return p2p::InvalidArgument("landmark significance must be in (0, 1)");
  }
  return p2p::Status::Ok();
}

int QualitativeIndex(std::span<const double> landmarks, double value, double tolerance) {
  P2P_CHECK(!landmarks.empty());
  P2P_CHECK(!std::isnan(value));
  for (size_t i = 0; i < landmarks.size(); ++i) {
    if (value < landmarks[i] - tolerance) return static_cast<int>(2 * i);
    if (value <= landmarks[i] + tolerance) return static_cast<int>(2 * i + 1);
  }
  return static_cast<int>(2 * landmarks.size());
}

double GStatistic(int64_t steps_below, int64_t events_below, int64_t steps_above,
                  int64_t events_above) {
  const double n = static_cast<double>(steps_below + steps_above);
  const double events = static_cast<double>(events_below + events_above);
  const double quiet = n - events;
  if (steps_below <= 0 || steps_above <= 0 || events <= 0 || quiet <= 0) return 0.0;
  const double below = static_cast<double>(steps_below);
  const double above = static_cast<double>(steps_above);
  const double eb = static_cast<double>(events_below);
  const double ea = static_cast<double>(events_above);
  const double g = Term(eb, below * events / n) + Term(below - eb, below * quiet / n) +
                   Term(ea, above * events / n) + Term(above - ea, above * quiet / n);
  return std::max(0.0, 2 * g);
}

double ChiSquared1Tail(double g) { return std::erfc(std::sqrt(std::max(0.0, g) / 2)); }

RewardHistogram::RewardHistogram(double bin_width) : bin_width_(bin_width) {
  P2P_CHECK(bin_width > 0 && std::isfinite(bin_width));
}

void RewardHistogram::Add(double value, bool rewarded) {
  P2P_CHECK(std::isfinite(value));
  Counts& c = bins_[static_cast<int64_t>(std::floor(value / bin_width_))];
  ++c.steps;
  ++steps_;
  if (rewarded) {
    ++c.events;
    ++events_;
  }
}

std::optional<LandmarkSplit> RewardHistogram::BestSplit(std::span<const double> landmarks,
                                                        const LandmarkConfig& config) const {
  P2P_CHECK(!landmarks.empty());
  // The landmarks as bin edges: bin b lies in the interval between edges e_i <= b < e_(i+1).
  std::vector<int64_t> edges;
  edges.reserve(landmarks.size());
  for (double l : landmarks) edges.push_back(static_cast<int64_t>(std::llround(l / bin_width_)));

  std::optional<LandmarkSplit> best;
  int64_t candidates = 0;
  std::vector<std::pair<int64_t, Counts>> interval;
  auto scan = [&] {
    Counts total;
    for (const auto& [bin, counts] : interval) {
      total.steps += counts.steps;
      total.events += counts.events;
    }
    if (total.events < config.min_events) return;
    Counts below;
    for (size_t j = 0; j + 1 < interval.size(); ++j) {
      below.steps += interval[j].second.steps;
      below.events += interval[j].second.events;
      const int64_t above_steps = total.steps - below.steps;
      if (below.steps < config.min_steps_per_side) continue;
      if (above_steps < config.min_steps_per_side) break;
      ++candidates;
      const double g =
          GStatistic(below.steps, below.events, above_steps, total.events - below.events);
      if (best && g <= best->g) continue;
      // Every edge between the two occupied bins splits the steps alike: take the middle one.
      const int64_t edge =
          interval[j].first + 1 + (interval[j + 1].first - interval[j].first - 1) / 2;
      LandmarkSplit split;
      split.landmark = static_cast<double>(edge) * bin_width_;
      split.g = g;
      split.p = ChiSquared1Tail(g);
      split.steps_below = below.steps;
      split.events_below = below.events;
      split.steps_above = above_steps;
      split.events_above = total.events - below.events;
      best = split;
    }
  };
  size_t next_edge = 0;  // the first edge above the current interval
  for (const auto& [bin, counts] : bins_) {
    bool new_interval = false;
    while (next_edge < edges.size() && bin >= edges[next_edge]) {
      ++next_edge;
      new_interval = true;
    }
    if (new_interval) {
      scan();
      interval.clear();
    }
    interval.emplace_back(bin, counts);
  }
  scan();
  if (!best) return std::nullopt;
  best->p_adjusted = std::min(1.0, best->p * static_cast<double>(candidates));
  if (!(best->p_adjusted < config.significance)) return std::nullopt;
  return best;
}

LandmarkFeatureSet::LandmarkFeatureSet(int num_variables, const LandmarkConfig& config)
    : config_(config),
      values_per_variable_(2 * (1 + config.max_learned) + 1),
      landmarks_(static_cast<size_t>(num_variables), std::vector<double>{0.0}) {
  P2P_CHECK(num_variables >= 0);
  P2P_CHECK(config_.Validate().ok());
  for (auto& l : landmarks_) l.reserve(1 + static_cast<size_t>(config_.max_learned));
}

std::span<const double> LandmarkFeatureSet::landmarks(int variable) const {
  return landmarks_[static_cast<size_t>(variable)];
}

bool LandmarkFeatureSet::has_room(int variable) const {
  return static_cast<int>(landmarks_[static_cast<size_t>(variable)].size()) <
         1 + config_.max_learned;
}

void LandmarkFeatureSet::Compute(std::span<const double> values, ActiveFeatures& out) const {
  P2P_CHECK(values.size() == landmarks_.size());
  out.Clear();
  for (size_t v = 0; v < values.size(); ++v) {
    if (std::isnan(values[v])) continue;
    const int variable = static_cast<int>(v);
    out.Add(FeatureIndex(variable, QualitativeIndex(landmarks_[v], values[v], config_.tolerance)));
  }
}

int LandmarkFeatureSet::AddLandmark(int variable, double landmark) {
  P2P_CHECK(has_room(variable));
  std::vector<double>& l = landmarks_[static_cast<size_t>(variable)];
  for (double present : l) P2P_CHECK(std::abs(present - landmark) > 2 * config_.tolerance);
  const auto at = std::lower_bound(l.begin(), l.end(), landmark);
  const int split = static_cast<int>(2 * (at - l.begin()));
  l.insert(at, landmark);
  return split;
}

}  // namespace bootstrap::learning
