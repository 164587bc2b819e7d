#include "agent/analysis/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <boost/math/distributions/students_t.hpp>

#include "pong/common/check.h"

namespace bootstrap::analysis {
namespace {

// P(T > |t|) for Student's t with df degrees of freedom, computed as the complement directly
// (no 1 - CDF cancellation for large |t|).
double StudentTUpperTail(double t, double df) {
  return boost::math::cdf(boost::math::complement(boost::math::students_t(df), std::fabs(t)));
}

}  // namespace

SampleStats Describe(std::span<const double> values) {
  SampleStats s;
  s.n = static_cast<int>(values.size());
  if (s.n == 0) return s;
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / s.n;
  if (s.n < 2) return s;
  double squares = 0;
  for (double v : values) squares += (v - s.mean) * (v - s.mean);
  s.variance = squares / (s.n - 1);
  return s;
}

Interval MeanConfidenceInterval(const SampleStats& sample, double level) {
  P2P_CHECK(level > 0 && level < 1);
  if (sample.n < 2) return {sample.mean, sample.mean};
  const double t = StudentTQuantile(0.5 + level / 2, sample.n - 1);
  const double half = t * std::sqrt(sample.variance / sample.n);
  return {sample.mean - half, sample.mean + half};
}

double StudentTCdf(double t, double df) {
  P2P_CHECK(df > 0);
  return boost::math::cdf(boost::math::students_t(df), t);
}

double StudentTQuantile(double p, double df) {
  P2P_CHECK(p > 0 && p < 1 && df > 0);
  return boost::math::quantile(boost::math::students_t(df), p);
}

std::optional<WelchResult> WelchTTest(const SampleStats& a, const SampleStats& b) {
  if (a.n < 2 || b.n < 2) return std::nullopt;
  WelchResult r;
  const double va = a.variance / a.n;
  const double vb = b.variance / b.n;
  const double se2 = va + vb;
  const double diff = a.mean - b.mean;
  if (se2 == 0) {
    r.df = a.n + b.n - 2;
    if (diff == 0) {
      r.t = 0;
      r.p_two_sided = 1;
      r.p_greater = 1;
    } else {
      r.t = diff > 0 ? std::numeric_limits<double>::infinity()
                     : -std::numeric_limits<double>::infinity();
      r.p_two_sided = 0;
      r.p_greater = diff > 0 ? 0 : 1;
    }
    return r;
  }
  r.t = diff / std::sqrt(se2);
  r.df = se2 * se2 / (va * va / (a.n - 1) + vb * vb / (b.n - 1));
  const double upper_tail = StudentTUpperTail(r.t, r.df);
  r.p_two_sided = std::min(1.0, 2 * upper_tail);
  r.p_greater = r.t > 0 ? upper_tail : 1.0 - upper_tail;
  return r;
}

std::optional<WelchResult> PairedTTest(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size() || a.size() < 2) return std::nullopt;
  std::vector<double> diff(a.size());
  for (size_t i = 0; i < a.size(); ++i) diff[i] = a[i] - b[i];
  const SampleStats d = Describe(diff);
  WelchResult r;
  r.df = d.n - 1;
  if (d.variance == 0) {
    r.t = d.mean == 0 ? 0
                      : (d.mean > 0 ? std::numeric_limits<double>::infinity()
                                    : -std::numeric_limits<double>::infinity());
    r.p_two_sided = d.mean == 0 ? 1 : 0;
    r.p_greater = d.mean > 0 ? 0 : 1;
    return r;
  }
  r.t = d.mean / std::sqrt(d.variance / d.n);
  const double upper_tail = StudentTUpperTail(r.t, r.df);
  r.p_two_sided = std::min(1.0, 2 * upper_tail);
  r.p_greater = r.t > 0 ? upper_tail : 1.0 - upper_tail;
  return r;
}

}  // namespace bootstrap::analysis
