// A client whose network vanishes without closing, over the real pong-server binary: a client
// process stopped with SIGSTOP keeps its TCP connection open, but its libzmq I/O thread
// answers no ZMTP heartbeat, so the server drops the connection after --heartbeat-timeout and
// closes the client's worlds after --disconnect-grace (long before --idle-timeout). Resumed
// with SIGCONT, the client reconnects and gets a clear error for the world it lost, and the
// server serves on.
//
// The stopped client is this test binary run again as `heartbeat_test --stopped-client
// ENDPOINT` (its own main below): it creates a world, prints its id, then on each line of
// standard input steps that world and prints "ok" or "error <code>: <message>".

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "common/process_stats.h"
#include "pong/client/client.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"

namespace {

using Clock = std::chrono::steady_clock;
using pong::testing::Connect;
using pong::testing::StartServer;

constexpr char kStoppedClientFlag[] = "--stopped-client";

// The stopped client's side (see the file comment); its exit code is 0 once stdin closes.
int RunStoppedClient(const std::string& endpoint) {
  pong::client::ClientOptions options;
  options.timeout_ms = 3000;
  auto client = pong::client::Client::Connect(endpoint, options);
  if (!client.ok()) {
    std::printf("error %d: %s\n", static_cast<int>(client.status().code()),
                client.status().message().c_str());
    return 1;
  }
  auto world = client->CreateWorld({}, 5);
  if (!world.ok()) {
    std::printf("error %d: %s\n", static_cast<int>(world.status().code()),
                world.status().message().c_str());
    return 1;
  }
  pong::client::Observation observation;
  if (const p2p::Status s = client->Reset(world->world_id(), std::nullopt, observation); !s.ok()) {
    std::printf("error %d: %s\n", static_cast<int>(s.code()), s.message().c_str());
    return 1;
  }
  std::printf("%llu\n", static_cast<unsigned long long>(world->world_id()));
  std::fflush(stdout);
  std::string line;
  while (std::getline(std::cin, line)) {
    const p2p::Status s = client->Step(world->world_id(), pong::client::Action::kUp, observation);
    if (s.ok()) {
      std::printf("ok\n");
    } else {
      std::printf("error %d: %s\n", static_cast<int>(s.code()), s.message().c_str());
    }
    std::fflush(stdout);
  }
  return 0;
}

// The stopped client as a child process, talked to over its standard input and output.
class StoppedClient {
 public:
  explicit StoppedClient(const std::string& endpoint) {
    int in[2];
    int out[2];
    if (pipe(in) != 0 || pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(in[0], STDIN_FILENO);
      dup2(out[1], STDOUT_FILENO);
      for (int fd : {in[0], in[1], out[0], out[1]}) close(fd);
      char self[4096] = {};
      const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
      if (n <= 0) _exit(126);
      execl(self, self, kStoppedClientFlag, endpoint.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    close(in[0]);
    close(out[1]);
    to_ = in[1];
    from_ = out[0];
  }
  StoppedClient(const StoppedClient&) = delete;
  StoppedClient& operator=(const StoppedClient&) = delete;
  ~StoppedClient() {
    if (to_ >= 0) close(to_);
    if (from_ >= 0) close(from_);
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

  pid_t pid() const { return pid_; }
  // Sends one line (a Step of its world).
  void Ask() { ASSERT_EQ(write(to_, "\n", 1), 1); }
  // Its next output line, or nullopt when none comes within `limit` (a hang guard).
  std::optional<std::string> Line(std::chrono::seconds limit) {
    const auto deadline = Clock::now() + limit;
    while (true) {
      if (const auto end = buffer_.find('\n'); end != std::string::npos) {
        std::string line = buffer_.substr(0, end);
        buffer_.erase(0, end + 1);
        return line;
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd item{from_, POLLIN, 0};
      if (poll(&item, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[512];
      const ssize_t n = read(from_, chunk, sizeof(chunk));
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, static_cast<size_t>(n));
    }
  }
  // Closes its standard input and returns its exit code once it exits within `limit`.
  std::optional<int> Finish(std::chrono::seconds limit) {
    close(to_);
    to_ = -1;
    const auto deadline = Clock::now() + limit;
    while (Clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return std::nullopt;
  }

 private:
  pid_t pid_ = -1;
  int to_ = -1;
  int from_ = -1;
  std::string buffer_;
};

bool HasWorld(pong::client::Client& observer, uint64_t id) {
  auto list = observer.ListWorlds(/*all_clients=*/true);
  EXPECT_TRUE(list.ok()) << list.status().message();
  if (!list.ok()) return false;
  return std::any_of(list->worlds().begin(), list->worlds().end(),
                     [id](const auto& w) { return w.world_id() == id; });
}

TEST(Heartbeat, AStoppedClientIsDroppedItsWorldsReapedAndOnResumingItGetsAClearError) {
  // Heartbeats every 0.2 s, a connection silent for 1 s is dead, its client's worlds go 1 s
  // later; the idle timeout (600 s) would never reap them within the test.
  auto server = StartServer({"--heartbeat-interval", "0.2", "--heartbeat-timeout", "1",
                             "--disconnect-grace", "1", "--idle-timeout", "600"});
  StoppedClient stopped(server.endpoint());
  const std::optional<std::string> created = stopped.Line(std::chrono::seconds(30));
  ASSERT_TRUE(created.has_value()) << "the client created no world";
  const uint64_t id = std::stoull(*created);
  stopped.Ask();
  ASSERT_EQ(stopped.Line(std::chrono::seconds(30)), "ok");

  auto observer = Connect(server);
  ASSERT_TRUE(HasWorld(observer, id));
  ASSERT_EQ(kill(stopped.pid(), SIGSTOP), 0);
  // A hang guard, far beyond the heartbeat timeout and the grace.
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (HasWorld(observer, id) && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_FALSE(HasWorld(observer, id)) << "the stopped client's world is still open";
  auto list = observer.ListWorlds(true);
  ASSERT_TRUE(list.ok()) << list.status().message();
  EXPECT_EQ(list->worlds_reaped(), 1u);

  ASSERT_EQ(kill(stopped.pid(), SIGCONT), 0);
  stopped.Ask();
  const std::optional<std::string> step = stopped.Line(std::chrono::seconds(30));
  ASSERT_TRUE(step.has_value()) << "the resumed client hangs";
  EXPECT_EQ(step->rfind("error " + std::to_string(static_cast<int>(p2p::StatusCode::kNotFound)), 0),
            0u)
      << *step;
  EXPECT_EQ(stopped.Finish(std::chrono::seconds(30)), 0);
  EXPECT_TRUE(server.Alive());
  EXPECT_TRUE(observer.ListWorlds(true).ok());
}

TEST(Heartbeat, AClientResumedWithinTheGraceKeepsItsWorld) {
  // The connection is dropped after 1 s of silence, the worlds only 60 s later: the client
  // resumed in between reconnects with its routing id and steps on.
  auto server = StartServer({"--heartbeat-interval", "0.2", "--heartbeat-timeout", "1",
                             "--disconnect-grace", "60", "--idle-timeout", "600"});
  auto observer = Connect(server);
  StoppedClient stopped(server.endpoint());
  const std::optional<std::string> created = stopped.Line(std::chrono::seconds(30));
  ASSERT_TRUE(created.has_value()) << "the client created no world";
  ASSERT_TRUE(observer.ListWorlds(true).ok());
  const size_t connected = p2p::OpenFds(server.pid()).value_or(0);
  ASSERT_EQ(kill(stopped.pid(), SIGSTOP), 0);
  // The server closes the stopped client's connection (a hang guard far beyond the timeout).
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (p2p::OpenFds(server.pid()).value_or(0) >= connected && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_LT(p2p::OpenFds(server.pid()).value_or(0), connected)
      << "the stopped client's connection stays open";
  ASSERT_EQ(kill(stopped.pid(), SIGCONT), 0);
  stopped.Ask();
  EXPECT_EQ(stopped.Line(std::chrono::seconds(30)), "ok");
  EXPECT_TRUE(HasWorld(observer, std::stoull(*created)));
  EXPECT_EQ(stopped.Finish(std::chrono::seconds(30)), 0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], kStoppedClientFlag) == 0) return RunStoppedClient(argv[2]);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
