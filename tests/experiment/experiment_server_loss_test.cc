// `bootstrap-agent experiment` (the binary) against real pong-server processes that die or go
// silent mid-run: a server killed with kill -9 while trials are in flight and restarted on its
// port, killed for good or stopped (SIGSTOP, its connections open) beside a second server, or
// stopped and continued, and a server killed and restarted during robustness's perception
// survey after the trials; each time the experiment finishes by itself with the trials.csv
// and summary.json of an undisturbed run, byte for byte. An error that is not a lost server
// still fails the run at once; `train` reruns its run and prints it once.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "tests/experiment/experiment_test_support.h"
#include "tests/support/restartable_server.h"
#include "tests/support/temp_path.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using pong::testing::RestartableServer;

// A hang guard for a run that should end well before it.
constexpr std::chrono::seconds kHangGuard(200);

// A small fig5: 16 units, run 4 at a time on each connection, so that the random agent's
// units finish while the learners' are still in flight.
const std::vector<std::string> kFig5 = {"experiment", "fig5",   "--trials", "4",
                                        "--episodes", "4",      "--batch",  "4",
                                        "--no-plots", "--seed", "3",        "--no-progress"};
// A small robustness run: one trial of each of its 16 units, then a perception survey of 8
// records (one per setting), one at a time.
const std::vector<std::string> kRobustness = {
    "experiment", "robustness", "--trials", "1", "--episodes", "1",
    "--jobs",     "1",          "--seed",   "3", "--no-plots", "--no-progress"};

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
      argv.reserve(args.size() + 1);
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
    root_ = pong::testing::UniqueTempPath("experiment_server_loss");
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  // `command` with `extra` arguments into root/name.
  std::vector<std::string> Run(const std::vector<std::string>& command, const std::string& name,
                               const std::vector<std::string>& extra) const {
    std::vector<std::string> args = command;
    args.insert(args.end(), {"--out", (root_ / name).string()});
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  std::vector<std::string> Fig5(const std::string& name,
                                const std::vector<std::string>& extra) const {
    return Run(kFig5, name, extra);
  }

  // An undisturbed run of `command` (kFig5 or kRobustness), made once for the suite's tests.
  fs::path Undisturbed(const std::vector<std::string>& command) {
    static std::map<std::vector<std::string>, fs::path> made;
    if (const auto it = made.find(command); it != made.end()) return it->second;
    fs::path dir = ReferenceRoot() / std::to_string(made.size());
    made[command] = dir;
    fs::remove_all(dir);
    RestartableServer server;
    if (!server.running()) return dir;
    std::vector<std::string> args = command;
    args.insert(args.end(), {"--out", dir.string(), "--server", server.endpoint()});
    Agent agent(args, root_ / "reference");
    EXPECT_EQ(agent.Wait(kHangGuard), 0) << agent.err();
    return dir;
  }
  static fs::path ReferenceRoot() {
    return fs::temp_directory_path() /
           fmt::format("experiment_server_loss_reference_{}", ::getpid());
  }
  static void TearDownTestSuite() { fs::remove_all(ReferenceRoot()); }

  // Waits until `dir`/`records` holds a file ending in `extension`; whether the run is then
  // still going with fewer than `total` of them. Polled every 5 ms.
  static bool WaitForSome(const fs::path& dir, const std::string& records,
                          const std::string& extension, int total, Agent& agent) {
    const auto deadline = Clock::now() + kHangGuard;
    while (Clock::now() < deadline && agent.Running()) {
      std::error_code ec;
      int found = 0;
      for (const auto& entry : fs::directory_iterator(dir / records, ec)) {
        found += entry.path().extension() == extension ? 1 : 0;
      }
      if (found >= 1) return found < total && agent.Running();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  // A finished unit of kFig5's 16, the others still to go (trials in flight).
  static bool WaitForSomeUnits(const fs::path& dir, Agent& agent) {
    return WaitForSome(dir, "units", ".csv", 16, agent);
  }
  // Until the agent has logged a line holding `text`; whether it did (within the hang guard).
  static bool WaitForLog(Agent& agent, const std::string& text) {
    const auto deadline = Clock::now() + kHangGuard;
    while (Clock::now() < deadline && agent.Running()) {
      if (agent.err().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return agent.err().find(text) != std::string::npos;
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
  const fs::path reference = Undisturbed(kFig5);
  RestartableServer server;
  ASSERT_TRUE(server.running());
  Agent agent(
      Fig5("restarted", {"--server", server.endpoint(), "--jobs", "1", "--server-wait", "120"}),
      root_ / "restarted");
  ASSERT_TRUE(WaitForSomeUnits(root_ / "restarted", agent)) << agent.err();
  server.KillNine();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  server.Restart();
  ASSERT_TRUE(server.running());
  ASSERT_EQ(agent.Wait(kHangGuard), 0) << agent.err();
  ExpectSameResults(reference, root_ / "restarted");
  const std::string log = agent.err();
  EXPECT_NE(log.find("server lost: trial "), std::string::npos) << log;
  EXPECT_NE(log.find("server " + server.endpoint() + " answers after"), std::string::npos) << log;
  EXPECT_NE(log.find("rerun: trial "), std::string::npos) << log;
  EXPECT_GE(Reruns(agent.out()), 1) << agent.out();
}

TEST_F(ServerLoss, AWorkerWhoseServerIsKilledForGoodMovesToTheNextServer) {
  const fs::path reference = Undisturbed(kFig5);
  RestartableServer doomed;
  RestartableServer survivor;
  ASSERT_TRUE(doomed.running() && survivor.running());
  // Worker 0 runs on the doomed server, worker 1 on the survivor.
  Agent agent(Fig5("failover", {"--server", doomed.endpoint(), "--server", survivor.endpoint(),
                                "--jobs", "2", "--server-wait", "120"}),
              root_ / "failover");
  ASSERT_TRUE(WaitForSomeUnits(root_ / "failover", agent)) << agent.err();
  doomed.KillNine();
  ASSERT_EQ(agent.Wait(kHangGuard), 0) << agent.err();
  ExpectSameResults(reference, root_ / "failover");
  const std::string log = agent.err();
  EXPECT_NE(log.find("server " + survivor.endpoint() + " answers after"), std::string::npos) << log;
  EXPECT_GE(Reruns(agent.out()), 1) << agent.out();
}

TEST_F(ServerLoss, AStoppedServerIsLeftForTheNextServer) {
  const fs::path reference = Undisturbed(kFig5);
  RestartableServer silent;
  RestartableServer survivor;
  ASSERT_TRUE(silent.running() && survivor.running());
  // One worker, on the server that goes silent with its connections open: its calls time out,
  // the probe of the silent server gets no handshake, and the next server takes the trials.
  Agent agent(Fig5("stopped", {"--server", silent.endpoint(), "--server", survivor.endpoint(),
                               "--jobs", "1", "--server-wait", "120"}),
              root_ / "stopped");
  ASSERT_TRUE(WaitForSomeUnits(root_ / "stopped", agent)) << agent.err();
  silent.Stop();
  ASSERT_EQ(agent.Wait(kHangGuard), 0) << agent.err();
  ExpectSameResults(reference, root_ / "stopped");
  const std::string log = agent.err();
  EXPECT_NE(log.find("server lost: trial "), std::string::npos) << log;
  EXPECT_NE(log.find("server " + survivor.endpoint() + " answers after"), std::string::npos) << log;
  EXPECT_GE(Reruns(agent.out()), 1) << agent.out();
}

TEST_F(ServerLoss, AStoppedServerThatComesBackIsWaitedFor) {
  const fs::path reference = Undisturbed(kFig5);
  RestartableServer server;
  ASSERT_TRUE(server.running());
  Agent agent(
      Fig5("continued", {"--server", server.endpoint(), "--jobs", "1", "--server-wait", "120"}),
      root_ / "continued");
  ASSERT_TRUE(WaitForSomeUnits(root_ / "continued", agent)) << agent.err();
  server.Stop();
  // Continued once the agent has taken the silence for a loss and waits for a server.
  ASSERT_TRUE(WaitForLog(agent, "waiting up to")) << agent.err();
  server.Continue();
  ASSERT_EQ(agent.Wait(kHangGuard), 0) << agent.err();
  ExpectSameResults(reference, root_ / "continued");
  const std::string log = agent.err();
  EXPECT_NE(log.find("server " + server.endpoint() + " answers after"), std::string::npos) << log;
  EXPECT_GE(Reruns(agent.out()), 1) << agent.out();
}

TEST_F(ServerLoss, TheRobustnessSurveyRunsAgainAfterALostServer) {
  const fs::path reference = Undisturbed(kRobustness);
  ASSERT_FALSE(Slurp(reference / "perception.json").empty());
  RestartableServer server;
  ASSERT_TRUE(server.running());
  Agent agent(Run(kRobustness, "survey", {"--server", server.endpoint(), "--server-wait", "120"}),
              root_ / "survey");
  // The trials are done and the survey has recorded a setting of its 8: the others are to go.
  ASSERT_TRUE(WaitForSome(root_ / "survey", "perception", ".json", 8, agent)) << agent.err();
  server.KillNine();
  // Restarted once the survey has lost its server (a server back within the client's timeout
  // would take the survey's next call as if nothing had happened).
  ASSERT_TRUE(WaitForLog(agent, "waiting up to")) << agent.err();
  server.Restart();
  ASSERT_TRUE(server.running());
  ASSERT_EQ(agent.Wait(kHangGuard), 0) << agent.err();
  ExpectSameResults(reference, root_ / "survey");
  EXPECT_EQ(Slurp(reference / "perception.json"), Slurp(root_ / "survey" / "perception.json"));
  const std::string log = agent.err();
  EXPECT_NE(log.find("server lost: the perception survey of trial 0 of setting "),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("rerun: the perception survey of trial 0 of setting "), std::string::npos)
      << log;
}

TEST_F(ServerLoss, AnErrorThatIsNotALostServerStillFailsTheRunAtOnce) {
  // One world per client: a connection's second trial is refused its world.
  RestartableServer server({"--max-client-worlds", "1"});
  ASSERT_TRUE(server.running());
  Agent agent(
      Fig5("refused", {"--server", server.endpoint(), "--jobs", "1", "--server-wait", "120"}),
      root_ / "refused");
  // A run that waited for a server would still be running here, within its 120 s wait.
  const std::optional<int> exit_code = agent.Wait(std::chrono::seconds(100));
  ASSERT_TRUE(exit_code.has_value()) << "still running: it waits instead of failing";
  EXPECT_EQ(*exit_code, 1);
  const std::string log = agent.err();
  EXPECT_NE(log.find("error: trial "), std::string::npos) << log;
  EXPECT_EQ(log.find("server lost"), std::string::npos) << log;
  EXPECT_EQ(log.find("waiting up to"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(root_ / "refused" / "summary.json"));
}

TEST_F(ServerLoss, TrainRerunsItsRunAfterALostServerAndPrintsItOnce) {
  RestartableServer server;
  ASSERT_TRUE(server.running());
  const std::string endpoint = server.endpoint();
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
  ASSERT_EQ(undisturbed.Wait(kHangGuard), 0) << undisturbed.err();

  Agent agent(train("restarted"), root_ / "restarted");
  const auto deadline = Clock::now() + kHangGuard;
  const auto lines = [&agent] {
    const std::string out = agent.out();
    return std::count(out.begin(), out.end(), '\n');
  };
  while (lines() < 6 && agent.Running() && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(agent.Running()) << "finished before the server could be killed: " << agent.out();
  server.KillNine();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  server.Restart();
  ASSERT_TRUE(server.running());
  ASSERT_EQ(agent.Wait(kHangGuard), 0) << agent.err();
  EXPECT_EQ(undisturbed.out(), agent.out());
  EXPECT_EQ(Slurp(root_ / "undisturbed.csv"), Slurp(root_ / "restarted.csv"));
  const std::string log = agent.err();
  EXPECT_NE(log.find("server lost: the training run on " + endpoint), std::string::npos) << log;
  EXPECT_NE(log.find("rerun: the training run on " + endpoint), std::string::npos) << log;
  EXPECT_NE(log.find("the training run reruns from seed 2: its "), std::string::npos) << log;
}

}  // namespace
}  // namespace bootstrap::experiment
