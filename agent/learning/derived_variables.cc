#include "agent/learning/derived_variables.h"

#include <cmath>
#include <limits>
#include <utility>

#include "pong/common/check.h"

namespace bootstrap::learning {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

DerivedVariables::DerivedVariables(std::vector<std::string> surface_names)
    : surface_names_(std::move(surface_names)) {
  const size_t n = surface_names_.size();
  for (const auto& s : surface_names_) variables_.push_back(Variable::Deriv(s));
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      variables_.push_back(Variable::Diff(surface_names_[i], surface_names_[j]));
    }
  }
  for (const auto& v : variables_) names_.push_back(v.Name());
  previous_.assign(n, kNaN);
  values_.assign(names_.size(), kNaN);
}

std::optional<int> DerivedVariables::Find(const Variable& variable) const {
  for (size_t i = 0; i < variables_.size(); ++i) {
    if (variables_[i] == variable) return static_cast<int>(i);
  }
  return std::nullopt;
}

void DerivedVariables::BeginEpisode() {
  for (double& p : previous_) p = kNaN;
}

void DerivedVariables::Update(std::span<const double> surface) {
  const size_t n = surface_names_.size();
  P2P_CHECK(surface.size() == n);
  size_t k = 0;
  // NaN propagates through the subtraction, so an untracked operand gives NaN by itself.
  for (size_t i = 0; i < n; ++i) values_[k++] = surface[i] - previous_[i];
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) values_[k++] = surface[i] - surface[j];
  }
  for (size_t i = 0; i < n; ++i) previous_[i] = surface[i];
}

}  // namespace bootstrap::learning
