#include "agent/analysis/trial_table.h"

#include <gtest/gtest.h>

namespace bootstrap::analysis {
namespace {

TrialRow SampleRow() {
  TrialRow row;
  row.agent = "y_l - y_p";
  row.trial = 7;
  row.world_seed = 18446744073709551615ULL;
  row.agent_seed = 42;
  row.record.episode = 3;
  row.record.hits = 12;
  row.record.steps = 1000;
  row.record.episode_return = 0.1 + 0.2;  // not exactly representable in short decimal
  row.record.reached_cap = true;
  row.record.variables = {"d(x_p)", "y_l - y_p"};
  return row;
}

TEST(TrialTable, RowsRoundTripExactly) {
  TrialRow empty_vars = SampleRow();
  empty_vars.record.variables.clear();
  empty_vars.record.episode_return = -1;
  empty_vars.record.reached_cap = false;
  const std::vector<TrialRow> rows = {SampleRow(), empty_vars};
  const std::string csv = FormatCsv(rows);
  auto parsed = ParseCsv(csv);
  ASSERT_TRUE(parsed.ok()) << parsed.status().message();
  EXPECT_EQ(*parsed, rows);
}

TEST(TrialTable, FormatIsTheDocumentedOne) {
  EXPECT_EQ(FormatCsvRow(SampleRow()),
            "\"y_l - y_p\",7,3,12,1000,0.30000000000000004,1,\"d(x_p);y_l - y_p\","
            "18446744073709551615,42\n");
  EXPECT_EQ(CsvHeader(),
            "agent,trial,episode,hits,steps,return,reached_cap,variables,world_seed,agent_seed\n");
}

TEST(TrialTable, TornWriteIsDetected) {
  std::string csv = FormatCsv({SampleRow()});
  csv.pop_back();  // the last line lost its newline: the write did not finish
  const auto parsed = ParseCsv(csv);
  ASSERT_FALSE(parsed.ok());
  EXPECT_EQ(parsed.status().code(), p2p::StatusCode::kDataLoss);
}

TEST(TrialTable, BadLinesAreNamed) {
  const std::string csv = CsvHeader() + "\"full\",1,2,x,4,5,0,\"\",1,2\n";
  const auto parsed = ParseCsv(csv);
  ASSERT_FALSE(parsed.ok());
  EXPECT_NE(parsed.status().message().find("line 2"), std::string::npos);
  EXPECT_FALSE(ParseCsv("agent,trial\n").ok());
  EXPECT_FALSE(ParseCsv(CsvHeader() + "\"full\",1,2\n").ok());
}

}  // namespace
}  // namespace bootstrap::analysis
