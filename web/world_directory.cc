#include "web/world_directory.h"

#include <optional>
#include <utility>

namespace pong::web {

WorldDirectory::WorldDirectory(std::vector<std::string> servers, std::vector<std::string> streams,
                               pong::client::ClientOptions options,
                               std::chrono::milliseconds interval)
    : options_(std::move(options)), interval_(interval) {
  {
    p2p::MutexLock lock(mutex_);
    for (size_t i = 0; i < servers.size(); ++i) {
      sources_.push_back({.server = servers[i],
                          .stream = i < streams.size() ? streams[i] : "",
                          .error = "not asked yet",
                          .worlds = {}});
    }
  }
  thread_ = std::thread([this] { Run(); });
}

WorldDirectory::~WorldDirectory() {
  {
    p2p::MutexLock lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

std::vector<SourceWorlds> WorldDirectory::Snapshot() const {
  p2p::MutexLock lock(mutex_);
  return sources_;
}

void WorldDirectory::Run() {
  std::vector<std::string> servers;
  {
    p2p::MutexLock lock(mutex_);
    for (const auto& source : sources_) servers.push_back(source.server);
  }
  std::vector<std::optional<pong::client::Client>> clients(servers.size());
  while (true) {
    for (size_t i = 0; i < servers.size(); ++i) {
      std::string error;
      std::vector<pong::v1::WorldSummary> worlds;
      if (!clients[i]) {
        auto connected = pong::client::Client::Connect(servers[i], options_);
        if (connected.ok()) {
          clients[i].emplace(std::move(*connected));
        } else {
          error = connected.status().message();
        }
      }
      if (clients[i]) {
        auto list = clients[i]->ListWorlds(/*all_clients=*/true);
        if (list.ok()) {
          worlds.assign(list->worlds().begin(), list->worlds().end());
        } else {
          error = list.status().message();
          clients[i].reset();  // connect afresh next time
        }
      }
      p2p::MutexLock lock(mutex_);
      sources_[i].error = std::move(error);
      sources_[i].worlds = std::move(worlds);
    }
    p2p::MutexLock lock(mutex_);
    const auto deadline = std::chrono::steady_clock::now() + interval_;
    while (!stop_ && lock.WaitUntil(wake_, deadline)) {
    }
    if (stop_) return;
  }
}

}  // namespace pong::web
