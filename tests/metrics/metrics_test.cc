#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "metrics/json_log.h"
#include "metrics/registry.h"

namespace pong::metrics {
namespace {

TEST(Registry, RendersTheTextFormatWithOneHelpAndTypePerFamily) {
  Registry r;
  r.AddCounter("pong_x_total", "Xs", {{"type", "a"}}).Increment(2);
  r.AddCounter("pong_x_total", "Xs", {{"type", "b"}});
  r.AddGauge("pong_y", "Y").Set(-1.5);
  EXPECT_EQ(r.Render(),
            "# HELP pong_x_total Xs\n# TYPE pong_x_total counter\n"
            "pong_x_total{type=\"a\"} 2\npong_x_total{type=\"b\"} 0\n"
            "# HELP pong_y Y\n# TYPE pong_y gauge\npong_y -1.5\n");
}

TEST(Registry, HistogramBucketsAreCumulativeWithInfSumAndCount) {
  Registry r;
  auto& h = r.AddHistogram("pong_h_seconds", "H", {0.1, 1});
  h.Observe(0.05);
  h.Observe(0.1);  // on a bound: counted in it (le = less or equal)
  h.Observe(5);
  EXPECT_EQ(r.Render(),
            "# HELP pong_h_seconds H\n# TYPE pong_h_seconds histogram\n"
            "pong_h_seconds_bucket{le=\"0.1\"} 2\npong_h_seconds_bucket{le=\"1\"} 2\n"
            "pong_h_seconds_bucket{le=\"+Inf\"} 3\npong_h_seconds_sum 5.15\n"
            "pong_h_seconds_count 3\n");
}

TEST(Registry, EscapesLabelValuesAndHelpAndWritesSpecialValues) {
  EXPECT_EQ(EscapeLabelValue("a\"b\\c\nd"), "a\\\"b\\\\c\\nd");
  EXPECT_EQ(EscapeHelp("a\\b\nc\""), "a\\\\b\\nc\"");
  EXPECT_EQ(FormatValue(std::numeric_limits<double>::infinity()), "+Inf");
  EXPECT_EQ(FormatValue(-std::numeric_limits<double>::infinity()), "-Inf");
  EXPECT_EQ(FormatValue(std::nan("")), "NaN");
  EXPECT_EQ(FormatValue(1e21), "1e+21");
}

TEST(JsonLog, EscapesQuotesBackslashesAndControlCharacters) {
  EXPECT_EQ(JsonEscape("a\"b\\c\nd\x01"), "a\\\"b\\\\c\\nd\\u0001");
}

TEST(RegistryDeathTest, ABadNameIsABug) {
  Registry r;
  EXPECT_DEATH(r.AddGauge("pong-bad", "dash"), "pong-bad");
}

}  // namespace
}  // namespace pong::metrics
