#include "agent/analysis/statistics.h"

#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

namespace bootstrap::analysis {
namespace {

// Reference values are from closed forms (stated) or high-precision evaluation of the same
// definitions (mpmath, 30 digits) and textbook tables.

TEST(Statistics, DescribeGivesMeanAndUnbiasedVariance) {
  const std::vector<double> v = {2, 4, 4, 4, 5, 5, 7, 9};
  const SampleStats s = Describe(v);
  EXPECT_EQ(s.n, 8);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_DOUBLE_EQ(s.variance, 32.0 / 7.0);  // squared deviations 32, divisor n - 1
}

TEST(Statistics, DescribeOfOneValueHasNoSpread) {
  const std::vector<double> v = {3.5};
  const SampleStats s = Describe(v);
  EXPECT_EQ(s.n, 1);
  EXPECT_DOUBLE_EQ(s.mean, 3.5);
  EXPECT_DOUBLE_EQ(s.variance, 0.0);
  const Interval ci = MeanConfidenceInterval(s);
  EXPECT_DOUBLE_EQ(ci.low, 3.5);
  EXPECT_DOUBLE_EQ(ci.high, 3.5);
}

TEST(Statistics, StudentTCdfMatchesKnownValues) {
  EXPECT_NEAR(StudentTCdf(1.0, 1), 0.75, 1e-14);  // Cauchy: 1/2 + atan(t)/pi
  // df = 2: 1/2 + t / (2 sqrt(2 + t^2)).
  EXPECT_NEAR(StudentTCdf(2.0, 2), 0.5 + 2.0 / (2.0 * std::sqrt(6.0)), 1e-14);
  EXPECT_NEAR(StudentTCdf(2.0, 5), 0.949030260585070822, 1e-13);
  EXPECT_NEAR(StudentTCdf(-1.5, 3.7), 0.106799084601006767, 1e-13);  // fractional df
  EXPECT_DOUBLE_EQ(StudentTCdf(0.0, 7), 0.5);
  // Far in the tail the CDF keeps its relative accuracy: 1/2 - atan(1e8)/pi = 1/(pi 1e8).
  EXPECT_NEAR(StudentTCdf(-1e8, 1) * 1e8, 1 / std::numbers::pi, 1e-12);
}

TEST(Statistics, StudentTQuantileMatchesTables) {
  // To a few units in the last place: relative 1e-14.
  const auto expect_quantile = [](double p, double df, double expected) {
    EXPECT_NEAR(StudentTQuantile(p, df), expected, 1e-14 * std::fabs(expected)) << p << " " << df;
  };
  expect_quantile(0.975, 1, 12.7062047361747046);
  expect_quantile(0.975, 2, 4.30265272974946385);
  expect_quantile(0.975, 4, 2.77644510519779436);
  expect_quantile(0.975, 10, 2.22813885198627475);
  expect_quantile(0.975, 30, 2.04227245630123831);
  expect_quantile(0.975, 199, 1.97195654425175383);
  expect_quantile(0.025, 10, -2.22813885198627475);
}

TEST(Statistics, ConfidenceIntervalUsesTheTQuantile) {
  // 1..5: mean 3, variance 2.5, standard error sqrt(0.5), t_{0.975,4} = 2.776445105.
  const std::vector<double> v = {1, 2, 3, 4, 5};
  const Interval ci = MeanConfidenceInterval(Describe(v));
  const double half = 2.77644510519779436 * std::sqrt(0.5);
  EXPECT_NEAR(ci.low, 3 - half, 1e-10);
  EXPECT_NEAR(ci.high, 3 + half, 1e-10);
}

TEST(Statistics, WelchTTestOnHandComputedSamples) {
  // a = 1..5 (mean 3, var 2.5), b = 2,4,..,10 (mean 6, var 10): se^2 = 0.5 + 2 = 2.5,
  // t = -3 / sqrt(2.5), df = 2.5^2 / (0.5^2/4 + 2^2/4) = 100/17.
  const std::vector<double> a = {1, 2, 3, 4, 5};
  const std::vector<double> b = {2, 4, 6, 8, 10};
  const auto r = WelchTTest(Describe(a), Describe(b));
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->t, -3 / std::sqrt(2.5), 1e-12);
  EXPECT_NEAR(r->df, 100.0 / 17.0, 1e-12);
  EXPECT_NEAR(r->p_two_sided, 0.107531194930627240, 1e-10);
  EXPECT_NEAR(r->p_greater, 0.946234402534686380, 1e-10);
  // Reversed, the one-sided p is the small one.
  const auto rev = WelchTTest(Describe(b), Describe(a));
  ASSERT_TRUE(rev.has_value());
  EXPECT_NEAR(rev->p_greater, 1 - 0.946234402534686380, 1e-10);
}

TEST(Statistics, WelchTTestMatchesPublishedExample) {
  // The first example of Welch's t-test on Wikipedia: t = -2.46, df = 24.99, p = 0.021.
  const std::vector<double> a = {27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1,
                                 21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4};
  const std::vector<double> b = {27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0,
                                 24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4};
  const auto r = WelchTTest(Describe(a), Describe(b));
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->t, -2.45535639828600905, 1e-10);
  EXPECT_NEAR(r->df, 24.9885292902314148, 1e-9);
  EXPECT_NEAR(r->p_two_sided, 0.0213780014628668422, 1e-10);
}

TEST(Statistics, WelchTTestDegenerateCases) {
  const std::vector<double> one = {1};
  const std::vector<double> twos = {2, 2, 2};
  const std::vector<double> fives = {5, 5};
  EXPECT_FALSE(WelchTTest(Describe(one), Describe(twos)).has_value());
  const auto same = WelchTTest(Describe(twos), Describe(twos));
  ASSERT_TRUE(same.has_value());
  EXPECT_EQ(same->t, 0);
  EXPECT_EQ(same->p_two_sided, 1);
  const auto apart = WelchTTest(Describe(fives), Describe(twos));
  ASSERT_TRUE(apart.has_value());
  EXPECT_TRUE(std::isinf(apart->t) && apart->t > 0);
  EXPECT_EQ(apart->p_greater, 0);
}

TEST(Statistics, PairedTTestOnHandComputedSamples) {
  // Differences 1, 2, 1, 0: mean 1, variance 2/3, standard error sqrt(1/6), t = sqrt(6), df 3.
  const std::vector<double> a = {5, 7, 9, 6};
  const std::vector<double> b = {4, 5, 8, 6};
  const auto r = PairedTTest(a, b);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->t, std::sqrt(6.0), 1e-12);
  EXPECT_DOUBLE_EQ(r->df, 3);
  EXPECT_NEAR(r->p_greater, 0.0458605566557859568, 1e-12);
  EXPECT_NEAR(r->p_two_sided, 2 * 0.0458605566557859568, 1e-12);
  // Welch's test, blind to the pairing, finds weaker evidence in the same data.
  const auto welch = WelchTTest(Describe(a), Describe(b));
  ASSERT_TRUE(welch.has_value());
  EXPECT_GT(welch->p_greater, r->p_greater);
  EXPECT_FALSE(PairedTTest(a, std::vector<double>{1, 2}).has_value());
}

}  // namespace
}  // namespace bootstrap::analysis
