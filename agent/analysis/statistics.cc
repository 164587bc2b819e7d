#include "agent/analysis/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/check.h"

namespace bootstrap::analysis {
namespace {

// Continued fraction of the incomplete beta (modified Lentz), valid for x < (a+1)/(a+b+2).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr int kMaxIterations = 500;
  constexpr double kEpsilon = 1e-16;
  constexpr double kTiny = 1e-300;
  const double qab = a + b;
  const double qap = a + 1.0;
  const double qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= kMaxIterations; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < kEpsilon) break;
  }
  return h;
}

// P(T > |t|) for Student's t with df degrees of freedom, computed directly (no 1 - CDF
// cancellation for large |t|).
double StudentTUpperTail(double t, double df) {
  if (std::isinf(t)) return 0.0;
  return 0.5 * RegularizedIncompleteBeta(df / 2, 0.5, df / (df + t * t));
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

double RegularizedIncompleteBeta(double a, double b, double x) {
  P2P_CHECK(a > 0 && b > 0 && x >= 0 && x <= 1);
  if (x == 0 || x == 1) return x;
  const double log_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(log_front);
  // The continued fraction converges fast on this side; use the symmetry I_x(a,b) =
  // 1 - I_{1-x}(b,a) on the other.
  if (x < (a + 1) / (a + b + 2)) return front * BetaContinuedFraction(a, b, x) / a;
  return 1.0 - front * BetaContinuedFraction(b, a, 1.0 - x) / b;
}

double StudentTCdf(double t, double df) {
  P2P_CHECK(df > 0);
  const double tail = StudentTUpperTail(t, df);
  return t > 0 ? 1.0 - tail : tail;
}

double StudentTQuantile(double p, double df) {
  P2P_CHECK(p > 0 && p < 1 && df > 0);
  if (p == 0.5) return 0.0;
  // The t distribution is symmetric: solve for the upper tail, then mirror.
  const bool upper = p > 0.5;
  const double target = upper ? p : 1.0 - p;
  double lo = 0.0;
  double hi = 1.0;
  while (StudentTCdf(hi, df) < target) {
    lo = hi;
    hi *= 2;
    P2P_CHECK(hi < 1e300);
  }
  // Bisection: the CDF is monotonic, 200 halvings exhaust double precision.
  for (int i = 0; i < 200 && hi - lo > 1e-14 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (StudentTCdf(mid, df) < target) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const double x = 0.5 * (lo + hi);
  return upper ? x : -x;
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
