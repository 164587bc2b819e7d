#include "agent/learning/weight_transfer.h"

#include <optional>

#include "agent/learning/qualitative.h"
#include "agent/learning/qualitative_feature_set.h"

namespace bootstrap::learning {
namespace {

std::optional<int> IndexOf(const std::vector<std::string>& names, const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

WeightTransfer Transfer(const QualitativeAgent& from, QualitativeAgent* to_copy,
                        const QualitativeAgent& to) {
  WeightTransfer t;
  const std::vector<std::string>& old_names = from.derived().names();
  const std::vector<std::string>& new_names = to.derived().names();
  for (size_t v = 0; v < new_names.size(); ++v) {
    const std::optional<int> old = IndexOf(old_names, new_names[v]);
    if (!old) {
      t.added.push_back(new_names[v]);
      continue;
    }
    t.kept.push_back(new_names[v]);
    if (to_copy == nullptr) continue;
    for (Qual q : {Qual::kNeg, Qual::kZero, Qual::kPos}) {
      const int src = QualitativeFeatureSet::FeatureIndex(*old, q);
      const int dst = QualitativeFeatureSet::FeatureIndex(static_cast<int>(v), q);
      for (int a = 0; a < kNumActions; ++a) {
        const Action action = ActionFromIndex(a);
        to_copy->learner().set_weight(dst, action, from.learner().weight(src, action));
      }
    }
  }
  for (const std::string& name : old_names) {
    if (!IndexOf(new_names, name)) t.dropped.push_back(name);
  }
  return t;
}

}  // namespace

WeightTransfer CarryWeights(const QualitativeAgent& from, QualitativeAgent& to) {
  return Transfer(from, &to, to);
}

WeightTransfer CompareVariables(const QualitativeAgent& from, const QualitativeAgent& to) {
  return Transfer(from, nullptr, to);
}

}  // namespace bootstrap::learning
