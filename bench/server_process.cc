#include "bench/server_process.h"

#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

namespace pong::bench {
namespace {

// `text` in single quotes for /bin/sh.
std::string ShellQuoted(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

}  // namespace

p2p::Result<PongServerBinary> ProbePongServer(const std::string& path) {
  if (access(path.c_str(), X_OK) != 0) {
    return p2p::Unavailable(fmt::format(
        "no executable pong-server at '{}' (build the pong-server target or pass --pong-server)",
        path));
  }
  FILE* pipe = popen((ShellQuoted(path) + " --help 2>&1").c_str(), "r");
  if (pipe == nullptr) return p2p::Unavailable(fmt::format("cannot run '{} --help'", path));
  std::string help;
  char buffer[4096];
  size_t n = 0;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) help.append(buffer, n);
  const int status = pclose(pipe);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 ||
      help.find("--ready-file") == std::string::npos) {
    return p2p::Unavailable(
        fmt::format("'{} --help' did not describe a pong-server (exit status {})", path, status));
  }
  return PongServerBinary{.path = path,
                          .has_threads_flag = help.find("--threads") != std::string::npos};
}

p2p::Result<std::unique_ptr<ServerProcess>> ServerProcess::StartPongServer(
    const PongServerBinary& binary, const std::string& bind, int threads,
    const std::vector<std::string>& extra_args) {
  std::vector<std::string> args = {binary.path, "--bind",      bind,  "--stream",
                                   "",          "--log-level", "warn"};
  if (binary.has_threads_flag) args.insert(args.end(), {"--threads", std::to_string(threads)});
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  return Launch(std::move(args), bind);
}

p2p::Result<std::unique_ptr<ServerProcess>> ServerProcess::StartEcho(const std::string& path,
                                                                     const std::string& bind,
                                                                     int busy_poll_us) {
  if (access(path.c_str(), X_OK) != 0) {
    return p2p::Unavailable(fmt::format(
        "no executable bare echo server at '{}' (build the pong-bench-echo target, pass "
        "--bare-echo, or --bare-server thread)",
        path));
  }
  return Launch({path, "--bind", bind, "--busy-poll-us", std::to_string(busy_poll_us)}, bind);
}

p2p::Result<std::unique_ptr<ServerProcess>> ServerProcess::Launch(std::vector<std::string> args,
                                                                  const std::string& bind) {
  static int counter = 0;
  std::unique_ptr<ServerProcess> p(new ServerProcess);
  p->ready_file_ = (std::filesystem::temp_directory_path() /
                    fmt::format("pong-bench-{}-{}.ready.json", getpid(), counter++))
                       .string();
  std::filesystem::remove(p->ready_file_);
  args.insert(args.end(), {"--ready-file", p->ready_file_});
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  const pid_t parent = getpid();
  p->pid_ = fork();
  if (p->pid_ < 0) return p2p::Unavailable("fork failed");
  if (p->pid_ == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(1);
    execv(argv[0], argv.data());
    std::perror("execv");
    _exit(127);
  }
  const std::string& binary = args.front();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::filesystem::exists(p->ready_file_)) {
      std::ifstream in(p->ready_file_);
      const auto ready = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
      if (!ready.is_discarded()) {
        p->endpoint_ = ready.value("endpoint", "");
        return p;
      }
    }
    if (!p->Alive()) {
      return p2p::Unavailable(
          fmt::format("{} exited before it listened at {} (its error is above)", binary, bind));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return p2p::Unavailable(fmt::format("{} did not listen at {} within 10 s", binary, bind));
}

bool ServerProcess::Alive() const {
  int status = 0;
  return pid_ > 0 && waitpid(pid_, &status, WNOHANG) == 0;
}

ServerProcess::~ServerProcess() {
  std::filesystem::remove(ready_file_);
  if (pid_ <= 0) return;
  kill(pid_, SIGTERM);
  for (int i = 0; i < 500; ++i) {
    if (waitpid(pid_, nullptr, WNOHANG) != 0) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
}

}  // namespace pong::bench
