// bootstrap-agent perceive: runs perception's learning period on a fresh world, then some
// episodes of babbling, and prints what the agent found from pixels alone, as the paper's
// Table I (objects, static percepts with values, dynamic percepts), the surface variables and
// the per-frame perception cost. --json prints the same as one JSON object.

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "agent/cli/commands.h"
#include "agent/cli/server_pool.h"
#include "agent/experiment/perception_survey.h"
#include "agent/perception/babbler.h"
#include "agent/perception/learning_period.h"
#include "agent/runtime/client_world.h"
#include "client/flags/number_checks.h"
#include "pong/common/rng.h"

namespace bootstrap::cli {
namespace {

using perception::LearnedPerceiver;
using perception::ObjectModel;
using perception::Percept;

struct PerceiveOptions {
  std::vector<std::string> servers;
  CurveKeyFiles key_files;
  int episodes = 5;
  uint64_t seed = 1;
  bool json = false;
};

// Per-frame cost of Observe over the episodes after learning.
struct Cost {
  size_t frames = 0;
  double median_us = 0;
  double mean_us = 0;
};

std::string PerceptLabel(Percept p, const ObjectModel& o) {
  return fmt::format("{}_{}", perception::PerceptName(p), o.name);
}

void PrintTable(const LearnedPerceiver& p, const Cost& cost, const std::string& endpoint,
                uint64_t world_id, double learn_seconds) {
  fmt::print("perception on {} (world {}): learning period {:.2f} s\n", endpoint, world_id,
             learn_seconds);
  fmt::print("background: {} of {} pixels on\n\n", p.background().CountOn(),
             p.background().pixel_count());
  fmt::print("{:<8} {:<44} {}\n", "object", "static percepts", "dynamic percepts");
  for (const ObjectModel& o : p.objects()) {
    std::string statics;
    std::string dynamics;
    for (Percept q : perception::kAllPercepts) {
      if (o.static_percepts.Contains(q)) {
        statics += fmt::format("{}={:.5g} ", PerceptLabel(q, o), o.values[static_cast<size_t>(q)]);
      } else {
        dynamics += PerceptLabel(q, o) + " ";
      }
    }
    fmt::print("{:<8} {:<44} {}\n", o.name, statics, dynamics);
  }
  std::string names;
  for (const std::string& n : p.surface_variable_names()) names += n + " ";
  fmt::print("\nsurface variables: {}\n", names);
  fmt::print("perception per frame over {} frames: median {:.2f} us, mean {:.2f} us\n", cost.frames,
             cost.median_us, cost.mean_us);
}

nlohmann::json ToJson(const LearnedPerceiver& p, const Cost& cost, double learn_seconds) {
  nlohmann::json json = experiment::PerceivedTableJson(p);
  json["perception_us_per_frame"] = {{"median", cost.median_us}, {"mean", cost.mean_us}};
  json["frames"] = cost.frames;
  json["learning_seconds"] = learn_seconds;
  return json;
}

int RunPerceive(const PerceiveOptions& opts) {
  auto pool = ServerPool::Open(opts.servers, opts.key_files);
  if (!pool.ok()) return Fail(pool.status().message());
  auto client = pool->Connect(0, "bootstrap-agent perceive");
  if (!client.ok()) return Fail(client.status().message());
  // The documented seed derivation: world and agent streams from the one root seed.
  auto spec = client->CreateWorld({}, p2p::DeriveSeed(opts.seed, "world"));
  if (!spec.ok()) return Fail(spec.status().message());
  const uint64_t world = spec->world_id();
  p2p::Rng rng(p2p::DeriveSeed(opts.seed, "agent"));

  using Clock = std::chrono::steady_clock;
  const Clock::time_point learn_start = Clock::now();
  runtime::ClientWorld pixels(*client, world);
  auto learned = perception::LearnPerception(pixels, rng);
  if (!learned.ok()) return Fail(learned.status().message());
  const double learn_seconds = std::chrono::duration<double>(Clock::now() - learn_start).count();
  LearnedPerceiver& perceiver = **learned;

  // Episodes of babbling after learning, timing each Observe.
  perception::Babbler babbler(static_cast<int>(spec->height()),
                              perception::PerceptionConfig{}.hold_min_fraction,
                              perception::PerceptionConfig{}.hold_max_fraction);
  std::vector<double> costs_us;
  for (int episode = 0; episode < opts.episodes; ++episode) {
    if (auto s = pixels.Reset(); !s.ok()) return Fail(s.message());
    perceiver.BeginEpisode();
    babbler.BeginEpisode();
    while (true) {
      const Clock::time_point t0 = Clock::now();
      perceiver.Observe(pixels.frame());
      costs_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      if (pixels.episode_over()) break;
      const auto action = babbler.Next(perception::Babbler::TrackingActions(), rng);
      if (auto s = pixels.Step(action); !s.ok()) return Fail(s.message());
    }
  }
  (void)client->CloseWorld(world);

  Cost cost;
  cost.frames = costs_us.size();
  if (!costs_us.empty()) {
    double sum = 0;
    for (double c : costs_us) sum += c;
    cost.mean_us = sum / static_cast<double>(costs_us.size());
    std::nth_element(costs_us.begin(),
                     costs_us.begin() + static_cast<std::ptrdiff_t>(costs_us.size() / 2),
                     costs_us.end());
    cost.median_us = costs_us[costs_us.size() / 2];
  }
  if (opts.json) {
    fmt::print("{}\n", ToJson(perceiver, cost, learn_seconds).dump(2));
  } else {
    PrintTable(perceiver, cost, client->endpoint(), world, learn_seconds);
  }
  return 0;
}

}  // namespace

void AddPerceiveCommand(CLI::App& app) {
  auto opts = std::make_shared<PerceiveOptions>();
  auto* cmd =
      app.add_subcommand("perceive",
                         "Learn perception from pixels and print the objects and surface variables "
                         "found (the paper's Table I)");
  cmd->add_option("--server", opts->servers,
                  "pong-server endpoint, e.g. tcp://127.0.0.1:5555 (none = embedded server)");
  AddCurveKeyFlags(*cmd, opts->key_files);
  cmd->add_option("--episodes", opts->episodes,
                  "Episodes of babbling after the learning period, to time perception")
      ->capture_default_str()
      ->check(pong::client::WholeAtLeast(0));
  cmd->add_option("--seed", opts->seed, "Root seed (world and agent seeds derive from it)")
      ->capture_default_str()
      ->check(pong::client::UnsignedWhole());
  cmd->add_flag("--json", opts->json, "Print one JSON object instead of the table");
  cmd->callback([opts] { throw CLI::RuntimeError(RunPerceive(*opts)); });
}

}  // namespace bootstrap::cli
