// pong-load against the real server: many concurrent clients, each on its own connection and
// world, all get their own replies (none crossed, none lost) and every level reports steps;
// with churn, clients that keep reconnecting are served throughout and leave the server as
// they found it (its worlds closed, its descriptors back). And the latency histogram that
// keeps a long soak's memory flat gives the quantiles to within its precision.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/conformance/latency_histogram.h"
#include "common/process_stats.h"
#include "tests/support/test_client.h"
#include "tests/support/tool_run.h"

namespace {

using Clock = std::chrono::steady_clock;
using pong::testing::RunTool;
using pong::testing::ToolRun;

// The whitespace-separated fields of each line of `output` that starts with `first` (the
// level rows: the client count; the interval rows: "interval").
std::vector<std::vector<std::string>> Rows(const std::string& output, const std::string& first) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::vector<std::string> fields;
    for (std::string word; words >> word;) fields.push_back(word);
    if (!fields.empty() && fields[0] == first) rows.push_back(std::move(fields));
  }
  return rows;
}

TEST(LatencyHistogram, QuantilesAreExactToAMicrosecondBelowAMillisecondAndToATenthOfAPercentAbove) {
  pong::conformance::LatencyHistogram histogram;
  EXPECT_EQ(histogram.Quantile(0.5), 0.0f);
  // 1,000 times of 1..1,000 us, then 1,000 of 1..1,000 ms.
  for (int i = 1; i <= 1000; ++i) histogram.Add(static_cast<float>(i) + 0.25f);
  for (int i = 1; i <= 1000; ++i) histogram.Add(static_cast<float>(i) * 1000.0f);
  EXPECT_EQ(histogram.count(), 2000u);
  EXPECT_EQ(histogram.Quantile(0.25), 501.0f);  // rank 500: the 501st time, 501.25 us
  EXPECT_EQ(histogram.max(), 1e6f);
  // Rank 1,980: 981 ms; rank 1,500: 501 ms; each within 0.1% below.
  EXPECT_LE(histogram.Quantile(0.99), 981'000.0f);
  EXPECT_GE(histogram.Quantile(0.99), 981'000.0f * 0.999f);
  EXPECT_LE(histogram.Quantile(0.75), 501'000.0f);
  EXPECT_GE(histogram.Quantile(0.75), 501'000.0f * 0.999f);
  EXPECT_GE(histogram.Quantile(1.0), 1e6f * 0.999f);

  // Two merged histograms count as one that saw all their times.
  pong::conformance::LatencyHistogram other;
  other.Add(5e9f);  // beyond the range: counts as its top
  histogram.Add(other);
  EXPECT_EQ(histogram.count(), 2001u);
  EXPECT_EQ(histogram.max(), 5e9f);
  EXPECT_GE(histogram.Quantile(1.0), 2.1e9f);
}

TEST(Load, ConcurrentClientsGetOnlyTheirOwnReplies) {
  auto server = pong::testing::StartServer();
  const ToolRun run = RunTool(std::string(PONG_LOAD_BINARY) + " --server " + server.endpoint() +
                              " --clients 4,48 --seconds 0.5");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("crossed=0 errors=0"), std::string::npos) << run.output;
  std::istringstream lines(run.output);
  std::string header;
  std::getline(lines, header);
  for (const int clients : {4, 48}) {
    int count = 0;
    double steps_per_second = 0;
    ASSERT_TRUE(lines >> count >> steps_per_second) << run.output;
    EXPECT_EQ(count, clients);
    EXPECT_GT(steps_per_second, 0) << run.output;
    std::string rest;
    std::getline(lines, rest);
  }
  EXPECT_TRUE(server.Alive());
}

TEST(Load, IntervalRowsShowEachIntervalAndTheServersWorldsMemoryAndDescriptors) {
  auto server = pong::testing::StartServer();
  const ToolRun run =
      RunTool(fmt::format("{} --server {} --clients 4 --seconds 1.2 "
                          "--report-every 0.3 --server-pid {}",
                          PONG_LOAD_BINARY, server.endpoint(), server.pid()));
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const auto intervals = Rows(run.output, "interval");
  // The header, then one row per interval that ends before the level does.
  ASSERT_GE(intervals.size(), 3u) << run.output;
  EXPECT_EQ(intervals[0][1], "at_s");
  for (size_t i = 1; i < intervals.size(); ++i) {
    const auto& row = intervals[i];
    ASSERT_EQ(row.size(), intervals[0].size()) << run.output;
    EXPECT_EQ(row[2], "4");               // clients
    EXPECT_GT(std::stod(row[3]), 0);      // steps/s of this interval
    EXPECT_EQ(row[row.size() - 3], "4");  // the four clients' worlds are open
    EXPECT_GT(std::stoul(row[row.size() - 2]), 1000u) << "resident kB";
    EXPECT_GT(std::stoul(row[row.size() - 1]), 4u) << "descriptors: at least the clients'";
  }
  EXPECT_TRUE(server.Alive());
}

// Each client reconnects as a new client every 20 steps and leaves its world behind, as a
// crashed worker does: the server serves every reconnect, then closes the left worlds after
// the grace and the connections' descriptors.
TEST(Load, ChurningClientsAreServedAndTheServerGetsItsWorldsAndDescriptorsBack) {
  auto server = pong::testing::StartServer({"--disconnect-grace", "0.5"});
  auto observer = pong::testing::Connect(server);
  ASSERT_TRUE(observer.ListWorlds(true).ok());
  const size_t idle_fds = p2p::OpenFds(server.pid()).value_or(0);
  ASSERT_GT(idle_fds, 0u) << "the server's /proc/PID/fd";
  const ToolRun run = RunTool(std::string(PONG_LOAD_BINARY) + " --server " + server.endpoint() +
                              " --clients 8 --seconds 1 --churn-every 20 --churn-mode new");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("crossed=0 errors=0"), std::string::npos) << run.output;
  const auto level = Rows(run.output, "8");
  ASSERT_EQ(level.size(), 1u) << run.output;
  EXPECT_GT(std::stoul(level[0][7]), 8u) << "reconnects: " << run.output;
  EXPECT_GT(std::stod(level[0][8]), 0) << "the reconnects' median latency: " << run.output;

  // Hang guard far beyond the 0.5 s grace.
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  size_t worlds = 0;
  for (;;) {
    auto listed = observer.ListWorlds(true);
    ASSERT_TRUE(listed.ok()) << listed.status().message();
    worlds = static_cast<size_t>(listed->worlds_size());
    if ((worlds == 0 && p2p::OpenFds(server.pid()).value_or(0) <= idle_fds) ||
        Clock::now() > deadline)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(worlds, 0u) << "worlds left open after the grace";
  EXPECT_LE(p2p::OpenFds(server.pid()).value_or(0), idle_fds) << "descriptors left open";
  EXPECT_TRUE(server.Alive());
}

// Each client reconnects with its routing id every 20 steps and steps on in the same world:
// the server hands the world to the new connection, so no step is refused.
TEST(Load, ClientsReconnectingWithTheirRoutingIdKeepTheirWorlds) {
  auto server = pong::testing::StartServer();
  const ToolRun run = RunTool(std::string(PONG_LOAD_BINARY) + " --server " + server.endpoint() +
                              " --clients 8 --seconds 1 --churn-every 20 --churn-mode same");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("crossed=0 errors=0"), std::string::npos) << run.output;
  const auto level = Rows(run.output, "8");
  ASSERT_EQ(level.size(), 1u) << run.output;
  EXPECT_GT(std::stoul(level[0][7]), 8u) << "reconnects: " << run.output;
  EXPECT_TRUE(server.Alive());
}

}  // namespace
