#include "agent/perception/tracker.h"

#include <algorithm>
#include <cmath>

namespace bootstrap::perception {

PerceptValues PerceptsOf(const Component& c) {
  return {c.centroid_x, c.centroid_y, static_cast<double>(c.area),
          static_cast<double>(c.perimeter)};
}

Tracker::Tracker(int id, const Component& first, SupportKind support, int64_t step,
                 const Params& params)
    : id_(id), params_(params), last_support_(support), values_(PerceptsOf(first)) {
  last_area_ = first.area;
  last_x_ = first.centroid_x;
  last_y_ = first.centroid_y;
  last_box_ = first.box;
  clean_box_ = first.box;
  supported_ = 1;
  if (support == SupportKind::kClean) ObserveClean(first, step);
}

void Tracker::Support(const Component& c, SupportKind support, int64_t step) {
  missed_ = 0;
  ++supported_;
  last_support_ = support;
  last_box_ = c.box;
  last_area_ = c.area;
  last_x_ = c.centroid_x;
  last_y_ = c.centroid_y;
  switch (support) {
    case SupportKind::kClean:
      ObserveClean(c, step);
      break;
    case SupportKind::kClipped:
      values_[static_cast<size_t>(Percept::kX)] = c.centroid_x;
      values_[static_cast<size_t>(Percept::kY)] = c.centroid_y;
      break;
    case SupportKind::kMerged:
      break;
  }
}

void Tracker::Miss() { ++missed_; }

void Tracker::Locate(const BoundingBox& box) {
  missed_ = 0;
  ++supported_;
  last_support_ = SupportKind::kMerged;
  last_box_ = box;
  last_area_ = clean_area();
  last_x_ = box.left + (box.width - 1) / 2.0;
  last_y_ = box.top + (box.height - 1) / 2.0;
  values_[static_cast<size_t>(Percept::kX)] = last_x_;
  values_[static_cast<size_t>(Percept::kY)] = last_y_;
}

void Tracker::ObserveClean(const Component& c, int64_t step) {
  const PerceptValues v = PerceptsOf(c);
  const int k = params_.change_confirmation;
  if (clean_ < k) {
    warmup_[static_cast<size_t>(clean_)] = v;
    if (clean_ + 1 == k) {
      // The reference: the median of the first k clean observations, percept by percept.
      for (size_t i = 0; i < v.size(); ++i) {
        std::array<double, kMaxConfirmation> column{};
        for (int j = 0; j < k; ++j)
          column[static_cast<size_t>(j)] = warmup_[static_cast<size_t>(j)][i];
        std::nth_element(column.begin(), column.begin() + k / 2, column.begin() + k);
        confirmed_[i] = column[static_cast<size_t>(k / 2)];
      }
    }
  } else {
    for (Percept p : kAllPercepts) {
      const auto i = static_cast<size_t>(p);
      const bool position = p == Percept::kX || p == Percept::kY;
      const double tolerance =
          position ? params_.position_tolerance : params_.shape_tolerance * std::abs(confirmed_[i]);
      if (std::abs(v[i] - confirmed_[i]) > tolerance) {
        if (++pending_[i] >= params_.change_confirmation) {
          dynamic_.Insert(p);  // p is in Delta_t: D grows, S shrinks
          confirmed_[i] = v[i];
          pending_[i] = 0;
        }
      } else {
        pending_[i] = 0;
      }
    }
  }
  if (clean_ > 0) {
    const auto dt = static_cast<double>(step - last_clean_step_);
    vx_ = (v[0] - values_[0]) / dt;
    vy_ = (v[1] - values_[1]) / dt;
  }
  for (size_t i = 0; i < v.size(); ++i) sums_[i] += v[i];
  values_ = v;
  clean_box_ = c.box;
  last_clean_step_ = step;
  ++clean_;
}

PerceptValues Tracker::MeanValues() const {
  if (clean_ == 0) return values_;
  PerceptValues mean{};
  for (size_t i = 0; i < mean.size(); ++i) mean[i] = sums_[i] / clean_;
  return mean;
}

}  // namespace bootstrap::perception
