#include "dataset/replay.h"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <bit>
#include <map>
#include <utility>
#include <vector>

namespace pong::dataset {
namespace {

size_t DifferingPixels(std::span<const uint8_t> a, std::span<const uint8_t> b) {
  size_t n = 0;
  for (size_t i = 0; i < a.size(); ++i)
    n += static_cast<size_t>(std::popcount(static_cast<unsigned>(a[i] ^ b[i])));
  return n;
}

// Compares `obs` with frame `t` of `e` (and, for a step, its outcome); "" when alike.
std::string Compare(const Episode& e, size_t t, const client::Observation& obs) {
  const size_t bytes = p2p::PackedSize(e.width, e.height);
  const auto recorded = std::span(e.frames).subspan(t * bytes, bytes);
  const auto frame = obs.frame();
  if (frame.width() != e.width || frame.height() != e.height) {
    return fmt::format("frame {} x {}, recorded {} x {}", frame.width(), frame.height(), e.width,
                       e.height);
  }
  if (const size_t pixels = DifferingPixels(recorded, frame.bytes()); pixels > 0) {
    return fmt::format("the frame differs in {} pixels", pixels);
  }
  if (t == 0) return "";
  const size_t i = t - 1;
  if (obs.reward != e.rewards[i]) {
    return fmt::format("reward {}, recorded {}", obs.reward, e.rewards[i]);
  }
  if (obs.terminated != (e.terminations[i] != 0)) {
    return fmt::format("terminated {}, recorded {}", obs.terminated, e.terminations[i] != 0);
  }
  const bool cut = e.cut_short && i + 1 == e.steps();
  if (!cut && obs.truncated != (e.truncations[i] != 0)) {
    return fmt::format("truncated {}, recorded {}", obs.truncated, e.truncations[i] != 0);
  }
  return "";
}

}  // namespace

p2p::Result<ReplayReport> Replay(const DatasetReader& reader, client::Client& client,
                                 const std::function<void(const std::string&)>& log,
                                 const ReplayHooks& hooks) {
  // The episodes of each world (with their ids), in dataset order; worlds in the order they
  // first appear.
  std::vector<std::string> world_order;
  std::map<std::string, std::vector<std::pair<int64_t, Episode>>> worlds;
  for (int64_t id = 0; id < reader.episodes(); ++id) {
    auto e = reader.ReadEpisode(id);
    if (!e.ok()) return e.status();
    auto& list = worlds[e->origin.world_key];
    if (list.empty()) world_order.push_back(e->origin.world_key);
    list.emplace_back(id, std::move(e).value());
  }
  ReplayReport report;
  for (const auto& key : world_order) {
    const auto& episodes = worlds[key];
    const Episode& first = episodes.front().second;
    if (!first.origin.replayable) {
      log(
          fmt::format("world '{}': {} episodes not replayable (recorded without the world's "
                      "seed and configuration)",
                      key, episodes.size()));
      report.episodes_unreplayable += static_cast<int64_t>(episodes.size());
      continue;
    }
    pong::v1::WorldConfig config;
    if (!google::protobuf::util::JsonStringToMessage(first.origin.world_config, &config).ok()) {
      return p2p::Status(p2p::StatusCode::kDataLoss,
                         fmt::format("{}: world '{}': world_config is not a pong.v1.WorldConfig "
                                     "in JSON: {}",
                                     reader.path(), key, first.origin.world_config));
    }
    auto spec = client.CreateWorld(config, first.origin.world_seed);
    if (!spec.ok()) return spec.status();
    const uint64_t world = spec->world_id();
    uint32_t previous = 0;
    bool diverged = false;  // an earlier episode of this world replayed differently
    client::Observation obs;
    for (const auto& [id, e] : episodes) {
      const std::string name = fmt::format("world '{}' episode {}", key, e.world_episode);
      if (!e.reset_seed && (diverged || e.world_episode != previous + 1)) {
        log(diverged
                ? fmt::format("{}: not replayed: an earlier episode of its world was not replayed",
                              name)
                : fmt::format("{}: not replayable: its world's episodes {}..{} are not in "
                              "the dataset",
                              name, previous + 1, e.world_episode - 1));
        ++report.episodes_unreplayable;
        diverged = true;
        continue;
      }
      previous = e.world_episode;
      if (auto s = client.Reset(world, e.reset_seed, obs); !s.ok()) return s;
      std::string difference = Compare(e, 0, obs);
      size_t t = 0;
      if (difference.empty() && hooks.frame) {
        if (auto s = hooks.frame(id, 0, world); !s.ok()) return s;
      }
      while (difference.empty() && t < e.steps()) {
        if (auto s = client.Step(world, static_cast<client::Action>(e.actions[t]), obs); !s.ok()) {
          return s;
        }
        ++t;
        difference = Compare(e, t, obs);
        if (difference.empty() && hooks.frame) {
          if (auto s = hooks.frame(id, t, world); !s.ok()) return s;
        }
      }
      if (!difference.empty()) {
        log(fmt::format("{}: step {}: {}", name, t, difference));
        ++report.episodes_differing;
        diverged = true;  // the world's state is no longer the recording's
        continue;
      }
      if (hooks.episode) {
        if (auto s = hooks.episode(id); !s.ok()) return s;
      }
      ++report.episodes_replayed;
      report.steps_replayed += static_cast<int64_t>(e.steps());
    }
    (void)client.CloseWorld(world);
  }
  return report;
}

}  // namespace pong::dataset
