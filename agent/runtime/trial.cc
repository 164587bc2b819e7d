#include "agent/runtime/trial.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "agent/learning/episode.h"
#include "agent/learning/landmark_agent.h"
#include "agent/learning/perceived_world.h"
#include "agent/learning/qualitative_agent.h"
#include "agent/perception/learning_period.h"
#include "agent/runtime/agent_factory.h"
#include "agent/runtime/client_world.h"
#include "agent/runtime/iterating_trial.h"
#include "agent/runtime/world_channel.h"
#include "agent/telemetry/trial_telemetry.h"
#include "pong/common/check.h"
#include "pong/common/rng.h"

namespace bootstrap::runtime {
namespace {

// The kinds that learn with Sarsa(lambda) over qualitative features (QualitativeAgent).
bool IsQualitative(AgentKind kind) {
  return kind != AgentKind::kRandom && kind != AgentKind::kTileDerived &&
         kind != AgentKind::kTileSurface && kind != AgentKind::kLandmarks;
}

// Every landmark the agent learned, as the event "landmark" after the episode it was learned
// after, in the order learned.
std::vector<TrialEvent> LandmarkEvents(const learning::LandmarkAgent& agent) {
  std::vector<TrialEvent> events;
  for (const learning::LearnedLandmark& l : agent.learned()) {
    events.push_back(
        {l.after_episode,
         -1,
         "landmark",
         -1,
         fmt::format("{}: a landmark at {} where the action's effect changes (statistic {:.4g}, "
                     "{} df, p {:.3g} adjusted; {} steps below, {} above)",
                     l.variable, l.split.landmark, l.split.statistic, l.split.df,
                     l.split.p_adjusted, l.split.steps_below, l.split.steps_above),
         {},
         {l.variable},
         {}});
  }
  return events;
}

bool Iterates(AgentKind kind) {
  return kind == AgentKind::kIterating || kind == AgentKind::kScratch || kind == AgentKind::kTruth;
}

// The trial's world as the agent's port: the world created first and, from learning episode
// spec.change->episode() on, the changed world (TrialSpec::change), created at that episode's
// reset. Every world it created is in world_ids(), for RunTrial to close.
class TrialWorld final : public PixelWorld {
 public:
  TrialWorld(pong::client::Client& client, StepChannel& channel, const TrialSpec& spec,
             uint64_t first_world)
      : client_(client), channel_(channel), spec_(spec), ids_{first_world} {
    worlds_.push_back(std::make_unique<ClientWorld>(channel, first_world));
  }

  // Before learning episode `episode`'s reset: moves to the changed world when the change
  // starts there; returns whether it did.
  p2p::Result<bool> BeforeEpisode(int episode) {
    if (!spec_.change || static_cast<int>(spec_.change->episode()) != episode) return false;
    pong::v1::WorldConfig config = ToProto(spec_.world_overrides);
    pong::v1::ScheduledChange* change = config.add_changes();
    *change = *spec_.change;
    change->set_episode(1);
    auto world =
        client_.CreateWorld(config, p2p::DeriveSeed(spec_.world_seed, "changed"), spec_.frames);
    if (!world.ok()) return world.status();
    ids_.push_back(world->world_id());
    worlds_.push_back(std::make_unique<ClientWorld>(channel_, world->world_id()));
    return true;
  }

  ClientWorld& first() { return *worlds_.front(); }
  pong::client::Client& client() { return client_; }
  uint64_t current_id() const { return ids_.back(); }
  const std::vector<uint64_t>& world_ids() const { return ids_; }

  p2p::Status Reset(std::optional<uint64_t> seed) override { return current().Reset(seed); }
  p2p::Status Step(Action action) override { return current().Step(action); }
  p2p::BitFrameView frame() const override { return current().frame(); }
  double reward() const override { return current().reward(); }
  bool terminated() const override { return current().terminated(); }
  bool truncated() const override { return current().truncated(); }

 private:
  ClientWorld& current() const { return *worlds_.back(); }

  pong::client::Client& client_;
  StepChannel& channel_;
  const TrialSpec& spec_;
  std::vector<uint64_t> ids_;
  std::vector<std::unique_ptr<ClientWorld>> worlds_;
};

p2p::Result<TrialResult> RunEpisodes(learning::Environment& env, learning::Agent& agent,
                                     const TrialSpec& spec, const EpisodeCallback& on_episode,
                                     TrialWorld& world) {
  const bool refines = spec.kind == AgentKind::kLeaveOneIn || spec.kind == AgentKind::kLeaveOneOut;
  const auto method = spec.kind == AgentKind::kLeaveOneIn
                          ? learning::RefinementMethod::kLeaveOneIn
                          : learning::RefinementMethod::kLeaveOneOut;
  TrialResult result;
  result.episodes.reserve(static_cast<size_t>(spec.episodes));
  for (int episode = 1; episode <= spec.episodes; ++episode) {
    if (auto changed = world.BeforeEpisode(episode); !changed.ok()) return changed.status();
    std::vector<std::string> variables = agent.VariablesInUse();
    auto stats = learning::RunEpisode(env, agent);
    if (!stats.ok()) return stats.status();
    EpisodeRecord record{*stats, episode, std::move(variables)};
    const learning::RefinementReport* refined_now = nullptr;
    if (refines &&
        learning::ShouldRefine(stats->hits, result.refinement.has_value(), spec.refinement)) {
      auto* qualitative = dynamic_cast<learning::QualitativeAgent*>(&agent);
      P2P_CHECK_MSG(qualitative, "MakeAgent builds loi/loo agents as QualitativeAgent");
      auto report = learning::Refine(env, *qualitative, method, spec.refinement,
                                     p2p::DeriveSeed(spec.agent_seed, "evaluation"));
      if (!report.ok()) return report.status();
      result.refinement = TrialRefinement{episode, std::move(report).value()};
      refined_now = &result.refinement->report;
    }
    if (on_episode) on_episode(record, refined_now);
    result.episodes.push_back(std::move(record));
    if (refined_now != nullptr && spec.refinement.evaluation_counts_as_episodes) {
      // The evaluation episodes take the next places of the trial's episodes.
      for (EpisodeRecord& evaluation :
           learning::EvaluationRecords(*refined_now, episode, spec.episodes - episode)) {
        episode = evaluation.episode;
        if (on_episode) on_episode(evaluation, nullptr);
        result.episodes.push_back(std::move(evaluation));
      }
    }
  }
  return result;
}

// The trial in its world `world`: perception's learning period, then the agent's episodes.
p2p::Result<TrialResult> RunInWorld(TrialWorld& world, const TrialSpec& spec,
                                    const EpisodeCallback& on_episode) {
  if (Iterates(spec.kind)) {
    Bootstrapper bootstrap = PerceptionBootstrapper(spec);
    if (spec.kind == AgentKind::kTruth) {
      if (!spec.reference_perception) {
        return p2p::InvalidArgument("the truth agent needs the experiment's reference perception");
      }
      bootstrap = [&spec, &world](PixelWorld&, int round) {
        return spec.reference_perception(
            world.client(), [&world] { return world.current_id(); }, round);
      };
    }
    return RunIteratingTrial(world, spec, bootstrap, on_episode,
                             [&world](int episode) { return world.BeforeEpisode(episode); });
  }
  ClientWorld& first = world.first();
  const uint64_t world_id = first.world_id();
  PixelWorld& pixels = world;
  std::unique_ptr<Perceiver> perceiver;
  if (spec.kind != AgentKind::kRandom) {
    p2p::Rng babble(p2p::DeriveSeed(spec.agent_seed, "perception"));
    auto learned = perception::LearnPerception(pixels, babble, spec.perception);
    if (!learned.ok()) return learned.status();
    perceiver = std::move(learned).value();
  }
  std::optional<telemetry::TrialTelemetry> observed;
  if ((spec.telemetry != nullptr || spec.perceived != nullptr) && perceiver != nullptr) {
    observed.emplace(spec.telemetry, pixels, first.observation(), world_id, *perceiver,
                     AgentKindName(spec.kind), spec.agent_seed, spec.telemetry_trial,
                     spec.perceived);
  }
  learning::PerceivedWorld env(observed ? observed->world() : pixels,
                               observed ? &observed->perceiver() : perceiver.get());
  auto agent = MakeAgent(spec.kind, env.surface_variable_names(),
                         p2p::DeriveSeed(spec.agent_seed, "policy"), spec.variable);
  if (!agent.ok()) return agent.status();
  EpisodeCallback episode_ended = on_episode;
  if (observed) {
    observed->AttachAgent(**agent);
    episode_ended = [&](const EpisodeRecord& record, const learning::RefinementReport* refined) {
      observed->EpisodeEnded(record, refined);
      if (on_episode) on_episode(record, refined);
    };
  }
  auto* qualitative = dynamic_cast<learning::QualitativeAgent*>(agent->get());
  P2P_CHECK_MSG(qualitative || !IsQualitative(spec.kind),
                "qualitative kinds build QualitativeAgent");
  if (!spec.load_weights.empty()) {
    if (auto s = qualitative->learner().LoadWeights(spec.load_weights); !s.ok()) return s;
  }
  auto result = RunEpisodes(env, **agent, spec, episode_ended, world);
  if (result.ok() && spec.kind == AgentKind::kLandmarks) {
    const auto* landmarks = dynamic_cast<const learning::LandmarkAgent*>(agent->get());
    P2P_CHECK_MSG(landmarks, "MakeAgent builds the landmarks agent as LandmarkAgent");
    result->events = LandmarkEvents(*landmarks);
  }
  if (result.ok() && !spec.save_weights.empty()) {
    if (auto s = qualitative->learner().SaveWeights(spec.save_weights); !s.ok()) return s;
  }
  return result;
}

}  // namespace

bool LostServer(const p2p::Status& status) {
  return status.code() == p2p::StatusCode::kUnavailable;
}

p2p::Result<AgentKind> ParseAgentKind(const std::string& name) {
  for (const auto& [kind, kind_name] : kAgentKindNames) {
    if (name == kind_name) return kind;
  }
  std::string known;
  for (const auto& entry : kAgentKindNames) {
    if (!known.empty()) known += '|';
    known += entry.second;
  }
  return p2p::InvalidArgument("unknown agent '" + name + "' (one of " + known + ")");
}

std::string AgentKindName(AgentKind kind) {
  for (const auto& [k, name] : kAgentKindNames) {
    if (kind == k) return std::string(name);
  }
  P2P_CHECK_MSG(false, "unknown AgentKind");
  return "";
}

p2p::Result<TrialResult> RunTrial(pong::client::Client& client, const TrialSpec& spec,
                                  const EpisodeCallback& on_episode) {
  LockStepChannel steps(client);
  return RunTrial(client, steps, spec, on_episode);
}

p2p::Result<TrialResult> RunTrial(pong::client::Client& client, StepChannel& steps,
                                  const TrialSpec& spec, const EpisodeCallback& on_episode) {
  if (spec.recorder != nullptr) {
    TrialRecorder& recorder = *spec.recorder;
    auto channel = recorder.Begin(steps);
    if (!channel.ok()) return channel.status();
    TrialSpec recorded = spec;
    recorded.recorder.reset();
    recorded.perceived = &recorder;
    auto result = RunTrial(client, **channel, recorded,
                           [&](const EpisodeRecord& r, const learning::RefinementReport* report) {
                             recorder.EpisodeEnded(r);
                             if (on_episode) on_episode(r, report);
                           });
    p2p::Status written = recorder.End(result.ok() ? p2p::Status::Ok() : result.status());
    if (result.ok() && !written.ok()) return written;
    return result;
  }
  if (spec.episodes < 0) return p2p::InvalidArgument("a trial needs episodes >= 0");
  if (auto s = spec.refinement.Validate(); !s.ok()) return s;
  if ((!IsQualitative(spec.kind) || Iterates(spec.kind)) &&
      (!spec.load_weights.empty() || !spec.save_weights.empty())) {
    return p2p::InvalidArgument("weights files are for qualitative agents, not '" +
                                AgentKindName(spec.kind) + "'");
  }
  auto world = client.CreateWorld(ToProto(spec.world_overrides), spec.world_seed, spec.frames);
  if (!world.ok()) return world.status();
  WorldChannel channel(steps, client.endpoint());
  TrialWorld trial_world(client, channel, spec, world->world_id());
  auto result = RunInWorld(trial_world, spec, on_episode);
  // A lost server has no world to close, and waiting for its reply would only delay the rerun.
  if (result.ok() || !LostServer(result.status())) {
    for (uint64_t id : trial_world.world_ids()) (void)client.CloseWorld(id);
  }
  return result;
}

}  // namespace bootstrap::runtime
