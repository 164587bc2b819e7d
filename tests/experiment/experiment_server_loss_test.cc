// `bootstrap-agent experiment` (the binary) against real pong-server processes that die
// mid-run: a server killed with kill -9 while trials are in flight and restarted on its port,
// or killed for good beside a second server, and the experiment finishes by itself with the
// trials.csv and summary.json of an undisturbed run, byte for byte; an error that is not a
// lost server still fails the run at once; `train` reruns its run and prints it once.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "tests/experiment/experiment_test_support.h"
#include "tests/support/server_process.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using pong::testing::ServerProcess;

// A small fig5: 16 units, run 4 at a time on each connection, so that the random agent's
// units finish while the learners' are still in flight.
const std::vector<std::string> kFig5 = {"experiment", "fig5",   "--trials", "4",
                                        "--episodes", "4",      "--batch",  "4",
                                        "--no-plots", "--seed", "3",        "--no-progress"};

// bootstrap-agent as a child process, its stdout and stderr in files.
class Agent {
 public:
  Agent(std::vector<std::string> args, const fs::path& log_prefix)
      : out_(log_prefix.string() + ".out"), err_(log_prefix.string() + ".err") {
    args.insert(args.begin(), BOOTSTRAP_AGENT_BINARY);
    pid_ = ::fork();
    if (pid_ == 0) {
      const int out = ::open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out < 0 || err < 0 || ::dup2(out, STDOUT_FILENO) < 0 || ::dup2(err, STDERR_FILENO) < 0) {
        ::_exit(126);
      }
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  Agent(const Agent&) = delete;
  Agent& operator=(const Agent&) = delete;
  ~Agent() {
    if (pid_ > 0 && !exit_code_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  // Its exit code, once it exits within `limit` (nullopt: still running, or killed).
  std::optional<int> Wait(std::chrono::seconds limit) {
    const auto deadline = Clock::now() + limit;
    while (!exit_code_ && Clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return exit_code_;
  }
  bool Running() { return !Wait(std::chrono::seconds(0)); }
  std::string out() const { return Slurp(out_); }
  std::string err() const { return Slurp(err_); }

 private:
  std::string out_;
  std::string err_;
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
};

class ServerLoss : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / fmt::format("experiment_server_loss_{}", ::getpid());
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  // Starts a pong-server with `args` into `server`.
  static void Start(std::optional<ServerProcess>& server,
                    const std::vector<std::string>& args = {}) {
    auto started = ServerProcess::Start(args);
    EXPECT_TRUE(started.ok()) << started.status().message();
    if (started.ok()) server.emplace(std::move(started).value());
  }
  static void KillNine(std::optional<ServerProcess>& server) {
    ::kill(server->pid(), SIGKILL);
    server.reset();  // returns once it is gone
  }

  // kFig5 with `extra` arguments into root/name.
  std::vector<std::string> Fig5(const std::string& name, std::vector<std::string> extra) const {
    std::vector<std::string> args = kFig5;
    args.insert(args.end(), {"--out", (root_ / name).string()});
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  // An undisturbed run of kFig5, made once for the suite's tests.
  fs::path Undisturbed() {
    static const fs::path reference = [this] {
      const fs::path dir = fs::temp_directory_path() /
                           fmt::format("experiment_server_loss_reference_{}", ::getpid());
      fs::remove_all(dir);
      std::optional<ServerProcess> server;
      Start(server);
      if (!server) return dir;
      std::vector<std::string> args = kFig5;
      args.insert(args.end(), {"--out", dir.string(), "--server", server->endpoint()});
      Agent agent(args, root_ / "reference");
      EXPECT_EQ(agent.Wait(std::chrono::seconds(200)), 0) << agent.err();
      return dir;
    }();
    return reference;
  }
  static void TearDownTestSuite() {
    fs::remove_all(fs::temp_directory_path() /
                   fmt::format("experiment_server_loss_reference_{}", ::getpid()));
  }

  // Waits until the run in `dir` has finished a unit; whether it then still has units to go
  // (trials in flight). Polled every 5 ms.
  static bool WaitForSomeUnits(const fs::path& dir, Agent& agent) {
    const auto deadline = Clock::now() + std::chrono::seconds(100);
    while (Clock::now() < deadline && agent.Running()) {
      std::error_code ec;
      int units = 0;
      for (const auto& entry : fs::directory_iterator(dir / "units", ec)) {
        units += entry.path().extension() == ".csv" ? 1 : 0;
      }
      if (units >= 1) return units < 16;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  static void ExpectSameResults(const fs::path& reference, const fs::path& run) {
    const std::string rows = Slurp(reference / "trials.csv");
    ASSERT_FALSE(rows.empty());
    EXPECT_EQ(rows, Slurp(run / "trials.csv"));
    EXPECT_EQ(Slurp(reference / "summary.json"), Slurp(run / "summary.json"));
  }

  // The "N rerun after a lost server" count the run printed.
  static int Reruns(const std::string& out) {
    std::smatch m;
    if (!std::regex_search(out, m, std::regex(R"((\d+) rerun after a lost server)"))) return -1;
    return std::stoi(m[1]);
  }

  fs::path root_;
};

TEST_F(ServerLoss, AServerKilledAndRestartedOnItsPortLeavesTheResultsUnchanged) {
  const fs::path reference = Undisturbed();
  std::optional<ServerProcess> server;
  Start(server);
  ASSERT_TRUE(server);
  const std::string endpoint = server->endpoint();
  Agent agent(Fig5("restarted", {"--server", endpoint, "--jobs", "1", "--server-wait", "120"}),
              root_ / "restarted");
  ASSERT_TRUE(WaitForSomeUnits(root_ / "restarted", agent)) << agent.err();
  KillNine(server);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Start(server, {"--bind", endpoint});
  ASSERT_TRUE(server);
  ASSERT_EQ(agent.Wait(std::chrono::seconds(200)), 0) << agent.err();
  ExpectSameResults(reference, root_ / "restarted");
  const std::string log = agent.err();
  EXPECT_NE(log.find("server lost: trial "), std::string::npos) << log;
  EXPECT_NE(log.find("server " + endpoint + " answers after"), std::string::npos) << log;
  EXPECT_NE(log.find("rerun: trial "), std::string::npos) << log;
  EXPECT_GE(Reruns(agent.out()), 1) << agent.out();
}

TEST_F(ServerLoss, AWorkerWhoseServerIsKilledForGoodMovesToTheNextServer) {
  const fs::path reference = Undisturbed();
  std::optional<ServerProcess> doomed;
  Start(doomed);
  std::optional<ServerProcess> survivor;
  Start(survivor);
  ASSERT_TRUE(doomed && survivor);
  // Worker 0 runs on the doomed server, worker 1 on the survivor.
  Agent agent(Fig5("failover", {"--server", doomed->endpoint(), "--server", survivor->endpoint(),
                                "--jobs", "2", "--server-wait", "120"}),
              root_ / "failover");
  ASSERT_TRUE(WaitForSomeUnits(root_ / "failover", agent)) << agent.err();
  KillNine(doomed);
  ASSERT_EQ(agent.Wait(std::chrono::seconds(200)), 0) << agent.err();
  ExpectSameResults(reference, root_ / "failover");
  const std::string log = agent.err();
  EXPECT_NE(log.find("server " + survivor->endpoint() + " answers after"), std::string::npos)
      << log;
  EXPECT_GE(Reruns(agent.out()), 1) << agent.out();
}

TEST_F(ServerLoss, AnErrorThatIsNotALostServerStillFailsTheRunAtOnce) {
  // One world per client: a connection's second trial is refused its world.
  std::optional<ServerProcess> server;
  Start(server, {"--max-client-worlds", "1"});
  ASSERT_TRUE(server);
  const Clock::time_point start = Clock::now();
  Agent agent(
      Fig5("refused", {"--server", server->endpoint(), "--jobs", "1", "--server-wait", "120"}),
      root_ / "refused");
  const std::optional<int> exit_code = agent.Wait(std::chrono::seconds(100));
  ASSERT_TRUE(exit_code.has_value()) << "still running: it waits instead of failing";
  EXPECT_EQ(*exit_code, 1);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 60);
  const std::string log = agent.err();
  EXPECT_NE(log.find("error: trial "), std::string::npos) << log;
  EXPECT_EQ(log.find("server lost"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(root_ / "refused" / "summary.json"));
}

TEST_F(ServerLoss, TrainRerunsItsRunAfterALostServerAndPrintsItOnce) {
  std::optional<ServerProcess> server;
  Start(server);
  ASSERT_TRUE(server);
  const std::string endpoint = server->endpoint();
  // Leave-one-in refines after episode 8 with 30 evaluation episodes: seconds of steps after
  // the fourth episode's line.
  const auto train = [&](const std::string& name) {
    return std::vector<std::string>{"train",
                                    "--agent",
                                    "loi",
                                    "--episodes",
                                    "10",
                                    "--seed",
                                    "2",
                                    "--server",
                                    endpoint,
                                    "--csv",
                                    (root_ / (name + ".csv")).string()};
  };
  Agent undisturbed(train("undisturbed"), root_ / "undisturbed");
  ASSERT_EQ(undisturbed.Wait(std::chrono::seconds(100)), 0) << undisturbed.err();

  Agent agent(train("restarted"), root_ / "restarted");
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  const auto lines = [&agent] {
    const std::string out = agent.out();
    return std::count(out.begin(), out.end(), '\n');
  };
  while (lines() < 6 && agent.Running() && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(agent.Running()) << "finished before the server could be killed: " << agent.out();
  KillNine(server);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Start(server, {"--bind", endpoint});
  ASSERT_TRUE(server);
  ASSERT_EQ(agent.Wait(std::chrono::seconds(100)), 0) << agent.err();
  EXPECT_EQ(undisturbed.out(), agent.out());
  EXPECT_EQ(Slurp(root_ / "undisturbed.csv"), Slurp(root_ / "restarted.csv"));
  const std::string log = agent.err();
  EXPECT_NE(log.find("server lost: the training run on " + endpoint), std::string::npos) << log;
  EXPECT_NE(log.find("rerun: the training run from seed 2 on " + endpoint), std::string::npos)
      << log;
}

}  // namespace
}  // namespace bootstrap::experiment
