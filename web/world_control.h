#pragma once

// WorldControl: the worlds pages create and play (pong-web --allow-control; docs/WEB.md,
// "Playing"). A thread of its own holds one client per source and runs the requests in order,
// so that the gateway's I/O thread never waits on a server. Each request's outcome is handed
// to its callback on that thread. Every world it created and did not close is closed when it
// is destroyed.

#include <condition_variable>
#include <deque>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "common/mutex.h"
#include "pong/client/client.h"
#include "pong/common/action.h"
#include "pong/common/status.h"
#include "web/viewer_command.h"

namespace pong::web {

class WorldControl {
 public:
  // `servers` are the --server endpoints, one per source; `options` their CURVE keys.
  WorldControl(std::vector<std::string> servers, pong::client::ClientOptions options);
  ~WorldControl();  // closes the worlds still open, then stops the thread
  WorldControl(const WorldControl&) = delete;
  WorldControl& operator=(const WorldControl&) = delete;

  // Creates a real-time world of the default configuration at `tick_rate_hz` on `source`
  // (seed `seed`) and resets it; `done` gets its id or the server's error.
  void Create(int source, double tick_rate_hz, uint64_t seed,
              std::function<void(p2p::Result<uint64_t>)> done) EXCLUDES(mutex_);
  // Sets the action of a world Create made (the latest action wins in a real-time world).
  void Act(WorldRef world, p2p::Action action, std::function<void(p2p::Status)> done)
      EXCLUDES(mutex_);
  // Closes a world Create made; errors are ignored (it may have been reaped).
  void Close(WorldRef world) EXCLUDES(mutex_);

 private:
  void Run();
  // The client of `source`, connected on first use; null with `error` set when it cannot be.
  pong::client::Client* ClientOf(int source, std::string& error);

  const std::vector<std::string> servers_;
  const pong::client::ClientOptions options_;
  std::vector<std::optional<pong::client::Client>> clients_;  // the thread's alone
  std::vector<WorldRef> open_;                                // the thread's alone
  p2p::Mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_ GUARDED_BY(mutex_);
  bool stop_ GUARDED_BY(mutex_) = false;
  std::thread thread_;
};

}  // namespace pong::web
