#pragma once

// WorldDirectory: the worlds open on every server pong-web was given, refreshed by a thread
// of its own (ListWorlds with all_clients, docs/protocol.md) so that a page asking for the list
// never waits on a server. A server that does not answer is listed with its error and asked
// again at the next refresh.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <string>
#include <thread>
#include <vector>

#include "common/mutex.h"
#include "pong/client/client.h"
#include "pong/v1/pong.pb.h"

namespace pong::web {

struct SourceWorlds {
  std::string server;  // its --server
  std::string stream;  // its --stream
  std::string error;   // why the last refresh failed; empty when it answered
  std::vector<pong::v1::WorldSummary> worlds;
};

class WorldDirectory {
 public:
  // Starts the refresh thread: every `interval`, ListWorlds of each `servers[i]` (with
  // `streams[i]` beside it) over `options`.
  WorldDirectory(std::vector<std::string> servers, std::vector<std::string> streams,
                 pong::client::ClientOptions options, std::chrono::milliseconds interval);
  ~WorldDirectory();  // stops the thread
  WorldDirectory(const WorldDirectory&) = delete;
  WorldDirectory& operator=(const WorldDirectory&) = delete;

  // The latest list, one entry per source in --server order. Thread-safe.
  std::vector<SourceWorlds> Snapshot() const EXCLUDES(mutex_);

 private:
  void Run();

  const pong::client::ClientOptions options_;
  const std::chrono::milliseconds interval_;
  mutable p2p::Mutex mutex_;
  std::condition_variable wake_;
  bool stop_ GUARDED_BY(mutex_) = false;
  std::vector<SourceWorlds> sources_ GUARDED_BY(mutex_);
  std::thread thread_;
};

}  // namespace pong::web
