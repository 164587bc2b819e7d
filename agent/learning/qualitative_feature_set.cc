#include "agent/learning/qualitative_feature_set.h"

#include <algorithm>
#include <cmath>

#include "pong/common/check.h"

namespace bootstrap::learning {

QualitativeFeatureSet::QualitativeFeatureSet(int num_variables, QualitativeConfig config)
    : config_(config), enabled_(static_cast<size_t>(num_variables), 1) {
  P2P_CHECK(num_variables >= 0);
  P2P_CHECK(config_.Validate().ok());
}

void QualitativeFeatureSet::EnableAll() { std::fill(enabled_.begin(), enabled_.end(), 1); }

int QualitativeFeatureSet::num_enabled() const {
  return static_cast<int>(std::count(enabled_.begin(), enabled_.end(), 1));
}

void QualitativeFeatureSet::Compute(std::span<const double> values, ActiveFeatures& out) const {
  P2P_CHECK(values.size() == enabled_.size());
  out.Clear();
  for (size_t v = 0; v < values.size(); ++v) {
    if (!enabled_[v] || std::isnan(values[v])) continue;
    out.Add(FeatureIndex(static_cast<int>(v), Qualify(values[v], config_.tolerance)));
  }
}

}  // namespace bootstrap::learning
