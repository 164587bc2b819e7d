#include "web/world_control.h"

#include <algorithm>
#include <optional>
#include <utility>

namespace pong::web {

WorldControl::WorldControl(std::vector<std::string> servers, pong::client::ClientOptions options)
    : servers_(std::move(servers)), options_(std::move(options)), clients_(servers_.size()) {
  thread_ = std::thread([this] { Run(); });
}

WorldControl::~WorldControl() {
  {
    p2p::MutexLock lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  for (const auto& world : open_) {
    std::string error;
    if (auto* client = ClientOf(world.source, error)) (void)client->CloseWorld(world.world_id);
  }
}

pong::client::Client* WorldControl::ClientOf(int source, std::string& error) {
  auto& client = clients_[static_cast<size_t>(source)];
  if (!client) {
    auto connected = pong::client::Client::Connect(servers_[static_cast<size_t>(source)], options_);
    if (!connected.ok()) {
      error = connected.status().message();
      return nullptr;
    }
    client.emplace(std::move(*connected));
  }
  return &*client;
}

void WorldControl::Create(int source, double tick_rate_hz, uint64_t seed,
                          std::function<void(p2p::Result<uint64_t>)> done) {
  p2p::MutexLock lock(mutex_);
  jobs_.emplace_back([this, source, tick_rate_hz, seed, done = std::move(done)] {
    std::string error;
    auto* client = ClientOf(source, error);
    if (client == nullptr) {
      done(p2p::Unavailable(error));
      return;
    }
    auto world = client->CreateWorld({}, seed, pong::v1::FRAME_ENCODING_PACKED_BITS, tick_rate_hz);
    if (!world.ok()) {
      done(world.status());
      return;
    }
    const WorldRef created{.source = source, .world_id = world->world_id()};
    open_.push_back(created);
    if (auto reset = client->Reset(created.world_id); !reset.ok()) {
      done(reset.status());
      return;
    }
    done(created.world_id);
  });
  wake_.notify_one();
}

void WorldControl::Act(WorldRef world, p2p::Action action, std::function<void(p2p::Status)> done) {
  p2p::MutexLock lock(mutex_);
  jobs_.emplace_back([this, world, action, done = std::move(done)] {
    std::string error;
    auto* client = ClientOf(world.source, error);
    if (client == nullptr) {
      done(p2p::Unavailable(error));
      return;
    }
    auto step = client->Step(world.world_id, action);
    done(step.ok() ? p2p::Status() : step.status());
  });
  wake_.notify_one();
}

void WorldControl::Close(WorldRef world) {
  p2p::MutexLock lock(mutex_);
  jobs_.emplace_back([this, world] {
    const auto it = std::find(open_.begin(), open_.end(), world);
    if (it == open_.end()) return;
    open_.erase(it);
    std::string error;
    if (auto* client = ClientOf(world.source, error)) (void)client->CloseWorld(world.world_id);
  });
  wake_.notify_one();
}

void WorldControl::Run() {
  while (true) {
    std::function<void()> job;
    {
      p2p::MutexLock lock(mutex_);
      while (!stop_ && jobs_.empty()) lock.Wait(wake_);
      if (stop_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();
  }
}

}  // namespace pong::web
