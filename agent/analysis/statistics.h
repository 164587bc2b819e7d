#pragma once

// The statistics the experiments report (paper Fig. 5 and 6): sample mean and variance, 95%
// confidence intervals of a mean with Student's t quantile, and Welch's unequal-variance and
// the paired t-test with their p-values. Student's t distribution is Boost.Math's
// (boost::math::students_t, default policy: evaluated in long double, errors throw), so the
// printed digits are those of the Boost version built against (Debian 12: 1.74).
// All functions are pure and thread-safe.

#include <optional>
#include <span>

namespace bootstrap::analysis {

// Summary of a sample: size, mean and the unbiased sample variance (divisor n - 1; 0 when
// n < 2).
struct SampleStats {
  int n = 0;
  double mean = 0;
  double variance = 0;
};

// Mean and unbiased variance of `values` (two-pass, for accuracy). Empty input -> n = 0.
SampleStats Describe(std::span<const double> values);

// A closed interval [low, high].
struct Interval {
  double low = 0;
  double high = 0;
};

// The two-sided `level` (0 < level < 1) confidence interval of the mean:
// mean -/+ t_{(1+level)/2, n-1} * sqrt(variance / n). With n < 2 the interval is the point
// {mean, mean} (no spread can be estimated).
Interval MeanConfidenceInterval(const SampleStats& sample, double level = 0.95);

// The CDF of Student's t distribution with `df` > 0 degrees of freedom (df need not be an
// integer, as Welch's test gives fractional df).
double StudentTCdf(double t, double df);

// The quantile (inverse CDF) of Student's t: the x with StudentTCdf(x, df) = p, 0 < p < 1.
double StudentTQuantile(double p, double df);

// Welch's t-test of sample a against sample b.
struct WelchResult {
  double t = 0;            // (mean_a - mean_b) / sqrt(var_a / n_a + var_b / n_b)
  double df = 0;           // Welch-Satterthwaite degrees of freedom
  double p_two_sided = 1;  // H1: mean_a != mean_b
  double p_greater = 1;    // H1: mean_a > mean_b (one-sided)
};

// Welch's test; nullopt when either sample has fewer than 2 values. When both variances are
// 0 the test is degenerate: equal means give t = 0 and p = 1; different means give
// t = +/-infinity and p = 0 in the direction of the difference.
std::optional<WelchResult> WelchTTest(const SampleStats& a, const SampleStats& b);

// The paired t-test of matched samples a[i], b[i] (e.g. two agents on the same trial seeds):
// Student's one-sample test of the differences a[i] - b[i] against 0, df = n - 1; the result
// fields mean the same as Welch's. nullopt when the sizes differ or n < 2. Zero variance of the
// differences is degenerate as in WelchTTest.
std::optional<WelchResult> PairedTTest(std::span<const double> a, std::span<const double> b);

}  // namespace bootstrap::analysis
