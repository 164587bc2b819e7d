#include "tests/support/server_process.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

namespace pong::testing {

p2p::Result<ServerProcess> ServerProcess::Start(const std::vector<std::string>& extra_args,
                                                const std::string& stderr_path,
                                                const std::string& stdout_path) {
  const char* binary = std::getenv("PONG_SERVER_BINARY");
  std::string path = binary != nullptr ? binary : PONG_SERVER_BINARY;
  static int counter = 0;
  ServerProcess p;
  p.ready_file_ = (std::filesystem::temp_directory_path() /
                   fmt::format("pong-server-{}-{}.ready.json", getpid(), counter++))
                      .string();
  std::filesystem::remove(p.ready_file_);

  const auto given = [&extra_args](const char* flag) {
    return std::find(extra_args.begin(), extra_args.end(), flag) != extra_args.end();
  };
  std::vector<std::string> args = {path, "--ready-file", p.ready_file_};
  if (!given("--bind")) args.insert(args.end(), {"--bind", "tcp://127.0.0.1:*"});
  if (!given("--stream")) args.insert(args.end(), {"--stream", "tcp://127.0.0.1:*"});
  if (!given("--log-level")) args.insert(args.end(), {"--log-level", "warn"});
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  p.pid_ = fork();
  if (p.pid_ < 0) return p2p::Unavailable("fork failed");
  if (p.pid_ == 0) {
    for (const auto& [file, stream] :
         {std::pair{&stderr_path, STDERR_FILENO}, std::pair{&stdout_path, STDOUT_FILENO}}) {
      if (file->empty()) continue;
      const int fd = open(file->c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0 || dup2(fd, stream) < 0) _exit(126);
      close(fd);
    }
    execv(argv[0], argv.data());
    std::perror("execv pong-server");
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::filesystem::exists(p.ready_file_)) {
      std::ifstream in(p.ready_file_);
      const auto ready = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
      if (!ready.is_discarded()) {
        p.endpoint_ = ready.value("endpoint", "");
        p.stream_ = ready.value("stream_endpoint", "");
        return p;
      }
    }
    if (!p.Alive()) return p2p::Unavailable(fmt::format("{} exited before it was ready", path));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return p2p::Unavailable(fmt::format("{} did not become ready within 10 s", path));
}

ServerProcess::ServerProcess(ServerProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      endpoint_(std::move(other.endpoint_)),
      stream_(std::move(other.stream_)),
      ready_file_(std::move(other.ready_file_)) {}

bool ServerProcess::Alive() const {
  if (pid_ <= 0) return false;
  int status = 0;
  return waitpid(pid_, &status, WNOHANG) == 0;
}

ServerProcess::~ServerProcess() {
  if (pid_ <= 0) return;
  kill(pid_, SIGTERM);
  for (int i = 0; i < 500; ++i) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) != 0) {
      std::filesystem::remove(ready_file_);
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  std::filesystem::remove(ready_file_);
}

}  // namespace pong::testing
