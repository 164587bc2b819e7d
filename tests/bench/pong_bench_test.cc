// pong-bench end to end: a tiny run over every transport, mode and encoding against the real
// pong-server prints one well-formed table row per project row and the same rows as JSON,
// every ratio to the bare transport finite and positive; bad options fail with a message that
// names them. Nothing here asserts a speed.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "tests/support/tool_run.h"

namespace {

using pong::testing::ToolRun;

ToolRun RunBench(const std::string& args) {
  return pong::testing::RunTool(std::string(PONG_BENCH_BINARY) + " " + args);
}

bool FinitePositive(double x) { return std::isfinite(x) && x > 0; }

// transport, mode, K, frames, threads ("-" for the in-process server), security
using RowKey = std::tuple<std::string, std::string, int, std::string, std::string, std::string>;

// The table's rows of `output`, keyed, each checked for a finite positive figure in every
// column from req_B on (a finite one for the rounded ratios, a finite non-negative one for the
// CPU per world-step, and "-" for the CPU of a server inside pong-bench: the in-process rows and
// the inproc echo); a row printed twice is a failure.
std::set<RowKey> TableRows(const std::string& output) {
  std::istringstream lines(output);
  std::string line;
  std::vector<std::string> header;
  std::set<RowKey> seen;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::vector<std::string> columns;
    for (std::string f; fields >> f;) columns.push_back(f);
    if (header.empty()) {
      header = columns;
      EXPECT_EQ(header.front(), "transport") << line;
      EXPECT_EQ(header.at(5), "security") << line;
      EXPECT_EQ(header.at(6), "metrics") << line;
      EXPECT_EQ(header.back(), "x_bare_p50") << line;
      continue;
    }
    EXPECT_EQ(columns.size(), header.size()) << line;
    if (columns.size() != header.size()) continue;
    // Every figure after the row's description (req_B onwards) is a finite positive number;
    // the ratios, printed to two decimals, may round to 0.00 when a loaded machine stalls a
    // bare round trip, so they are checked for being positive in the JSON instead.
    const bool in_process = columns[0] == "inproc" || columns[0] == "embedded";
    for (size_t i = 7; i < columns.size(); ++i) {
      const bool server_cpu = header[i] == "srv_cpu_us" || header[i] == "bare_srv_cpu_us";
      if (server_cpu && in_process) {
        EXPECT_EQ(columns[i], "-") << header[i] << " in: " << line;
        continue;
      }
      // A row of a few hundredths of a second may see no tick of a child's CPU clock.
      const bool cpu = server_cpu || header[i] == "cpu_us" || header[i] == "bare_cpu_us";
      const double x = std::stod(columns[i]);
      const bool ratio = header[i] == "x_bare" || header[i] == "x_bare_p50";
      EXPECT_TRUE(ratio || cpu ? std::isfinite(x) && x >= 0 : FinitePositive(x))
          << header[i] << " in: " << line;
    }
    EXPECT_TRUE(seen.insert({columns[0], columns[1], std::stoi(columns[2]), columns[3], columns[4],
                             columns[5]})
                    .second)
        << "row printed twice: " << line;
  }
  return seen;
}

class PongBenchRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    json_path_ = new std::string((std::filesystem::temp_directory_path() /
                                  ("pong-bench-test-" + std::to_string(getpid()) + ".json"))
                                     .string());
    run_ = new ToolRun(RunBench(
        "--transports tcp,ipc,inproc,embedded --modes lock-step,pipelined,batch --batch-sizes 1,16 "
        "--depth 4 --frames packed,row-runs --threads 1,2 --duration 0.02 --warmup 0.01 "
        "--rounds 2 --quiet --json " +
        *json_path_));
    std::ifstream in(*json_path_);
    json_ = new nlohmann::json(nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove(*json_path_);
    delete json_path_;
    delete run_;
    delete json_;
  }

  // The rows the options above ask for: 4 transports x 4 shapes x 2 encodings, with threads 1
  // and 2 over tcp and ipc when the server takes --threads (else 1 only), the in-process
  // servers over inproc and embedded.
  static std::set<RowKey> ExpectedRows(bool threads_flag) {
    std::set<RowKey> rows;
    const std::vector<std::pair<std::string, int>> shapes = {
        {"lock-step", 1}, {"pipelined", 4}, {"batch", 1}, {"batch", 16}};
    for (const std::string transport : {"tcp", "ipc", "inproc", "embedded"}) {
      std::vector<std::string> threads = {"1"};
      if (threads_flag) threads.emplace_back("2");
      if (transport == "inproc" || transport == "embedded") threads = {"-"};
      for (const auto& [mode, k] : shapes) {
        for (const std::string frames : {"packed", "row-runs"}) {
          for (const std::string& t : threads) {
            rows.insert({transport, mode, k, frames, t, "plain"});
          }
        }
      }
    }
    return rows;
  }

  static std::string* json_path_;
  static ToolRun* run_;
  static nlohmann::json* json_;
};

std::string* PongBenchRun::json_path_ = nullptr;
ToolRun* PongBenchRun::run_ = nullptr;
nlohmann::json* PongBenchRun::json_ = nullptr;

TEST_F(PongBenchRun, PrintsOneWellFormedRowPerRequestedRowWithFinitePositiveRatios) {
  ASSERT_EQ(run_->exit_status, 0) << run_->output;
  ASSERT_FALSE(json_->is_discarded()) << "no JSON at " << *json_path_;
  EXPECT_EQ(TableRows(run_->output),
            ExpectedRows(json_->at("pong_server_threads_flag").get<bool>()))
      << run_->output;
}

TEST_F(PongBenchRun, JsonHasEveryRowWithItsRoundsPayloadsAndRatios) {
  ASSERT_EQ(run_->exit_status, 0) << run_->output;
  ASSERT_FALSE(json_->is_discarded()) << "no JSON at " << *json_path_;
  const bool threads_flag = json_->at("pong_server_threads_flag").get<bool>();
  std::set<RowKey> seen;
  for (const nlohmann::json& row : json_->at("rows")) {
    const std::string threads =
        row.at("threads").is_null() ? "-" : std::to_string(row.at("threads").get<int>());
    const RowKey key = {row.at("transport").get<std::string>(),
                        row.at("mode").get<std::string>(),
                        row.at("k").get<int>(),
                        row.at("frames").get<std::string>(),
                        threads,
                        row.at("security").get<std::string>()};
    seen.insert(key);
    SCOPED_TRACE(row.dump());
    EXPECT_TRUE(FinitePositive(row.at("x_bare").get<double>()));
    EXPECT_TRUE(FinitePositive(row.at("x_bare_p50").get<double>()));
    EXPECT_TRUE(FinitePositive(row.at("median").at("steps_per_second").get<double>()));
    EXPECT_TRUE(FinitePositive(row.at("bare_median").at("steps_per_second").get<double>()));
    // CPU per world-step: pong-bench's own always; the server's where it is another process
    // (pong-server over tcp and ipc), null where it runs inside pong-bench.
    EXPECT_GE(row.at("median").at("cpu_us").get<double>(), 0);
    const bool separate = std::get<0>(key) == "tcp" || std::get<0>(key) == "ipc";
    EXPECT_EQ(row.at("median").at("server_cpu_us").is_number(), separate);
    EXPECT_EQ(row.at("bare_median").at("server_cpu_us").is_number(), separate);
    EXPECT_EQ(row.at("rounds").size(), 2u);
    // A packed frame is 7,500 bytes; a row-run frame of Pong a few hundred; a batch's reply
    // carries one per item.
    const auto reply_bytes = row.at("reply_bytes").get<double>();
    const int items = std::get<1>(key) == "batch" ? std::get<2>(key) : 1;
    if (std::get<3>(key) == "packed") {
      EXPECT_GT(reply_bytes, 7500.0 * items);
    } else {
      EXPECT_LT(reply_bytes, 2000.0 * items);
    }
    EXPECT_GT(row.at("request_bytes").get<double>(), 0);
  }
  EXPECT_EQ(seen, ExpectedRows(threads_flag));
  EXPECT_EQ(json_->at("notes").empty(), threads_flag) << json_->at("notes").dump();
}

// The rows of a `--json -` run's output, keyed, each checked for finite positive ratios (the
// JSON's, which the table rounds to two decimals).
std::set<RowKey> JsonRows(const std::string& output) {
  const auto json = nlohmann::json::parse(output, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(json.is_discarded()) << output;
  std::set<RowKey> seen;
  if (json.is_discarded()) return seen;
  for (const nlohmann::json& row : json.at("rows")) {
    SCOPED_TRACE(row.dump());
    EXPECT_TRUE(FinitePositive(row.at("x_bare").get<double>()));
    EXPECT_TRUE(FinitePositive(row.at("x_bare_p50").get<double>()));
    const std::string threads =
        row.at("threads").is_null() ? "-" : std::to_string(row.at("threads").get<int>());
    seen.insert({row.at("transport").get<std::string>(), row.at("mode").get<std::string>(),
                 row.at("k").get<int>(), row.at("frames").get<std::string>(), threads,
                 row.at("security").get<std::string>()});
  }
  return seen;
}

// ROW_DELTA rows: lock-step and batch rows run, with the CPU columns; the pipelined mode, whose
// raw replies hold no previous frame to draw a delta onto, has no row-delta row.
TEST(PongBench, RowDeltaRowsRunInLockStepAndBatchModes) {
  const ToolRun run = RunBench(
      "--transports tcp,embedded --modes lock-step,batch,pipelined --batch-sizes 8 --depth 2 "
      "--frames row-delta --threads 1 --duration 0.02 --warmup 0.01 --rounds 1 --quiet --json -");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_EQ(JsonRows(run.output),
            (std::set<RowKey>{{"tcp", "lock-step", 1, "row-delta", "1", "plain"},
                              {"tcp", "batch", 8, "row-delta", "1", "plain"},
                              {"embedded", "lock-step", 1, "row-delta", "-", "plain"},
                              {"embedded", "batch", 8, "row-delta", "-", "plain"}}))
      << run.output;
  const auto report = nlohmann::json::parse(run.output, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(report.is_discarded());
  for (const auto& row : report.at("rows")) {
    EXPECT_GT(row.at("median").at("cpu_us").get<double>(), 0) << row.dump();
  }
}

// CURVE rows: a pong-server with keys made for the run answers a client holding an authorized
// key, beside the plain rows of the same shapes; and a busy-polling client and servers.
TEST(PongBench, CurveRowsRunBesidePlainOnesAndBusyPollRuns) {
  const ToolRun curve = RunBench(
      "--transports tcp --modes lock-step,batch --batch-sizes 16 --frames packed --threads 1 "
      "--security plain,curve --duration 0.02 --warmup 0.01 --rounds 1 --quiet --json -");
  ASSERT_EQ(curve.exit_status, 0) << curve.output;
  std::set<RowKey> expected;
  for (const std::string security : {"plain", "curve"}) {
    expected.insert({"tcp", "lock-step", 1, "packed", "1", security});
    expected.insert({"tcp", "batch", 16, "packed", "1", security});
  }
  EXPECT_EQ(JsonRows(curve.output), expected) << curve.output;

  const ToolRun spin = RunBench(
      "--transports tcp,inproc --modes lock-step --frames packed --threads 1 --busy-poll-us 20 "
      "--server-busy-poll-us 5 --duration 0.02 --warmup 0.01 --rounds 1 --quiet --json -");
  ASSERT_EQ(spin.exit_status, 0) << spin.output;
  EXPECT_EQ(JsonRows(spin.output),
            (std::set<RowKey>{{"tcp", "lock-step", 1, "packed", "1", "plain"},
                              {"inproc", "lock-step", 1, "packed", "-", "plain"}}))
      << spin.output;
  const auto options = nlohmann::json::parse(spin.output, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(options.is_discarded());
  EXPECT_EQ(options.at("busy_poll_us").get<int>(), 20);
  EXPECT_EQ(options.at("server_busy_poll_us").get<int>(), 5);
}

// Rows against a pong-server serving --metrics beside rows against one without, the same
// shapes in the same run.
TEST(PongBench, MetricsRowsRunBesideRowsWithout) {
  const ToolRun run = RunBench(
      "--transports tcp --modes lock-step,batch --batch-sizes 16 --frames packed --threads 1 "
      "--metrics off,on --duration 0.02 --warmup 0.01 --rounds 1 --quiet --json -");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const auto json = nlohmann::json::parse(run.output, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(json.is_discarded()) << run.output;
  std::set<std::tuple<std::string, int, std::string>> seen;
  for (const nlohmann::json& row : json.at("rows")) {
    EXPECT_TRUE(FinitePositive(row.at("median").at("steps_per_second").get<double>()));
    seen.insert({row.at("mode").get<std::string>(), row.at("k").get<int>(),
                 row.at("metrics").get<std::string>()});
  }
  EXPECT_EQ(seen, (std::set<std::tuple<std::string, int, std::string>>{{"lock-step", 1, "off"},
                                                                       {"lock-step", 1, "on"},
                                                                       {"batch", 16, "off"},
                                                                       {"batch", 16, "on"}}))
      << run.output;
}

TEST(PongBench, UnknownTransportIsRefusedByName) {
  const ToolRun run = RunBench("--transports tcp,udp --duration 0.01 2>&1");
  EXPECT_EQ(run.exit_status, 2) << run.output;
  EXPECT_NE(
      run.output.find("--transports: unknown value 'udp' (valid: tcp, ipc, inproc, embedded)"),
      std::string::npos)
      << run.output;
}

TEST(PongBench, MissingServerBinaryIsNamedAndInprocRowsNeedNone) {
  const ToolRun tcp =
      RunBench("--transports tcp --pong-server /nonexistent/pong-server --duration 0.01 2>&1");
  EXPECT_EQ(tcp.exit_status, 1) << tcp.output;
  EXPECT_NE(tcp.output.find("no executable pong-server at '/nonexistent/pong-server'"),
            std::string::npos)
      << tcp.output;

  const ToolRun inproc = RunBench(
      "--transports inproc --modes lock-step --frames packed --pong-server "
      "/nonexistent/pong-server --duration 0.01 --warmup 0 --rounds 1 --quiet");
  EXPECT_EQ(inproc.exit_status, 0) << inproc.output;
  EXPECT_NE(inproc.output.find("inproc    lock-step"), std::string::npos) << inproc.output;
}

}  // namespace
