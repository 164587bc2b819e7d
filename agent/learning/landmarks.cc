#include "agent/learning/landmarks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "pong/common/check.h"

namespace bootstrap::learning {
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

double ChiSquaredTail(double x, int df) {
  P2P_CHECK(df == 1 || df == 2);
  const double v = std::max(0.0, x);
  return df == 1 ? std::erfc(std::sqrt(v / 2)) : std::exp(-v / 2);
}

double ReturnInflation(double gamma) {
  P2P_CHECK(gamma >= 0 && gamma < 1);
  return (1 + gamma) / (1 - gamma);
}

ActionEffectTest TestActionEffect(const ActionMoments& below, const ActionMoments& above,
                                  double inflation) {
  P2P_CHECK(inflation >= 1);
  double within = 0;  // the within-cell sum of squares
  int64_t steps = 0;
  int cells = 0;
  double weights = 0, weighted = 0;
  std::array<double, kNumActions> difference{}, weight{};
  int both = 0;
  for (size_t j = 0; j < below.size(); ++j) {
    for (const ReturnMoments* m : {&below[j], &above[j]}) {
      if (m->steps == 0) continue;
      const auto n = static_cast<double>(m->steps);
      within += std::max(0.0, m->sum_squares - m->sum * m->sum / n);
      steps += m->steps;
      ++cells;
    }
    if (below[j].steps == 0 || above[j].steps == 0) continue;
    const auto nb = static_cast<double>(below[j].steps);
    const auto na = static_cast<double>(above[j].steps);
    difference[j] = above[j].sum / na - below[j].sum / nb;
    weight[j] = nb * na / (nb + na);
    weights += weight[j];
    weighted += weight[j] * difference[j];
    ++both;
  }
  ActionEffectTest test;
  if (both < 2 || steps <= cells) return test;
  test.df = both - 1;
  const double shift = weighted / weights;
  double interaction = 0;
  for (size_t j = 0; j < difference.size(); ++j) {
    interaction += weight[j] * (difference[j] - shift) * (difference[j] - shift);
  }
  const double variance = within / static_cast<double>(steps - cells);
  if (variance > 0) {
    test.statistic = interaction / (variance * inflation);
  } else {
    test.statistic = interaction > 0 ? std::numeric_limits<double>::infinity() : 0.0;
  }
  test.p = ChiSquaredTail(test.statistic, test.df);
  return test;
}

ReturnHistogram::ReturnHistogram(double bin_width, double inflation)
    : bin_width_(bin_width), inflation_(inflation) {
  P2P_CHECK(bin_width > 0 && std::isfinite(bin_width));
  P2P_CHECK(inflation >= 1 && std::isfinite(inflation));
}

void ReturnHistogram::Add(double value, Action action, double ret, bool rewarded) {
  P2P_CHECK(std::isfinite(value) && std::isfinite(ret));
  Counts& c = bins_[static_cast<int64_t>(std::floor(value / bin_width_))];
  c.actions[static_cast<size_t>(ActionIndex(action))].Add(ret);
  ++steps_;
  if (rewarded) {
    ++c.events;
    ++events_;
  }
}

std::optional<LandmarkSplit> ReturnHistogram::BestSplit(std::span<const double> landmarks,
                                                        const LandmarkConfig& config) const {
  P2P_CHECK(!landmarks.empty());
  // The landmarks as bin edges: bin b lies in the interval between edges e_i <= b < e_(i+1).
  std::vector<int64_t> edges;
  edges.reserve(landmarks.size());
  for (double l : landmarks) edges.push_back(static_cast<int64_t>(std::llround(l / bin_width_)));

  auto steps_of = [](const ActionMoments& m) {
    int64_t n = 0;
    for (const ReturnMoments& r : m) n += r.steps;
    return n;
  };
  std::optional<LandmarkSplit> best;
  int64_t candidates = 0;
  std::vector<std::pair<int64_t, const Counts*>> interval;
  auto scan = [&] {
    ActionMoments total{};
    int64_t total_events = 0;
    for (const auto& [bin, counts] : interval) {
      for (size_t j = 0; j < total.size(); ++j) total[j] += counts->actions[j];
      total_events += counts->events;
    }
    if (total_events < config.min_events) return;
    const int64_t total_steps = steps_of(total);
    ActionMoments below{};
    int64_t below_events = 0;
    for (size_t k = 0; k + 1 < interval.size(); ++k) {
      for (size_t j = 0; j < below.size(); ++j) below[j] += interval[k].second->actions[j];
      below_events += interval[k].second->events;
      const int64_t below_steps = steps_of(below);
      const int64_t above_steps = total_steps - below_steps;
      if (below_steps < config.min_steps_per_side) continue;
      if (above_steps < config.min_steps_per_side) break;
      ++candidates;
      ActionMoments above = total;
      for (size_t j = 0; j < above.size(); ++j) {
        above[j].steps -= below[j].steps;
        above[j].sum -= below[j].sum;
        above[j].sum_squares -= below[j].sum_squares;
      }
      const ActionEffectTest test = TestActionEffect(below, above, inflation_);
      if (test.df == 0) continue;
      if (best && (test.p > best->p || (test.p == best->p && test.statistic <= best->statistic))) {
        continue;
      }
      // Every edge between the two occupied bins splits the steps alike: take the middle one.
      const int64_t edge =
          interval[k].first + 1 + (interval[k + 1].first - interval[k].first - 1) / 2;
      LandmarkSplit split;
      split.landmark = static_cast<double>(edge) * bin_width_;
      split.statistic = test.statistic;
      split.df = test.df;
      split.p = test.p;
      split.steps_below = below_steps;
      split.events_below = below_events;
      split.steps_above = above_steps;
      split.events_above = total_events - below_events;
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
    interval.emplace_back(bin, &counts);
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
