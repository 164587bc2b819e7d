// bootstrap-agent random: motor babbling, one line per episode. The smallest end-to-end run
// (client, world, episodes) and the baseline every learning agent is compared with.

#include <fmt/format.h>

#include "agent/cli/commands.h"
#include "agent/cli/server_pool.h"
#include "common/rng.h"

namespace bootstrap::cli {
namespace {

struct RandomOptions {
  std::vector<std::string> servers;
  int episodes = 5;
  uint64_t seed = 1;
};

int RunRandom(const RandomOptions& opts) {
  auto pool = ServerPool::Open(opts.servers);
  if (!pool.ok()) {
    fmt::print(stderr, "error: {}\n", pool.status().message());
    return 1;
  }
  auto client = pool->Connect(0, "bootstrap-agent random");
  if (!client.ok()) {
    fmt::print(stderr, "error: {}\n", client.status().message());
    return 1;
  }
  // The documented seed derivation: world and agent streams from the one root seed.
  auto spec = client->CreateWorld({}, p2p::DeriveSeed(opts.seed, "world"));
  if (!spec.ok()) {
    fmt::print(stderr, "error: {}\n", spec.status().message());
    return 1;
  }
  p2p::Rng rng(p2p::DeriveSeed(opts.seed, "agent"));
  fmt::print("random agent on {} (world {}), {} episodes\n", client->endpoint(), spec->world_id(),
             opts.episodes);
  fmt::print("{:>7} {:>5} {:>6} {:>7}\n", "episode", "hits", "steps", "return");
  pong::client::Observation obs;
  for (int episode = 1; episode <= opts.episodes; ++episode) {
    auto first = client->Reset(spec->world_id());
    if (!first.ok()) {
      fmt::print(stderr, "error: {}\n", first.status().message());
      return 1;
    }
    int hits = 0;
    double ret = 0;
    do {
      const auto action = static_cast<pong::client::Action>(rng.UniformInt(3));
      if (auto s = client->Step(spec->world_id(), action, obs); !s.ok()) {
        fmt::print(stderr, "error: {}\n", s.message());
        return 1;
      }
      hits += obs.reward > 0 ? 1 : 0;
      ret += obs.reward;
    } while (!obs.episode_over());
    fmt::print("{:>7} {:>5} {:>6} {:>7}\n", episode, hits, obs.step, ret);
  }
  (void)client->CloseWorld(spec->world_id());
  return 0;
}

}  // namespace

void AddRandomCommand(CLI::App& app) {
  auto opts = std::make_shared<RandomOptions>();
  auto* cmd = app.add_subcommand("random", "Play episodes with uniformly random actions");
  cmd->add_option("--server", opts->servers,
                  "pong-server endpoint, e.g. tcp://127.0.0.1:5555 (none = embedded server)");
  cmd->add_option("--episodes", opts->episodes, "Episodes to play")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", opts->seed, "Root seed (world and agent seeds derive from it)")
      ->capture_default_str();
  cmd->callback([opts] { throw CLI::RuntimeError(RunRandom(*opts)); });
}

}  // namespace bootstrap::cli
