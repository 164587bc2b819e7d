#include "agent/runtime/iterating_trial.h"

#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "agent/learning/episode.h"
#include "agent/learning/perceived_world.h"
#include "agent/learning/qualitative_agent.h"
#include "agent/learning/refinement.h"
#include "agent/learning/weight_transfer.h"
#include "agent/perception/learning_period.h"
#include "agent/perception/watched_perceiver.h"
#include "pong/common/check.h"
#include "pong/common/rng.h"

namespace bootstrap::runtime {
namespace {

// Perception's perceiver, watched for change.
class PixelPerceiver final : public WatchingPerceiver {
 public:
  PixelPerceiver(std::unique_ptr<perception::LearnedPerceiver> perceiver,
                 const perception::ChangeDetectorConfig& config)
      : perceiver_(std::move(perceiver)), watched_(*perceiver_, config) {}

  void BeginEpisode() override { watched_.BeginEpisode(); }
  void Observe(p2p::BitFrameView frame) override { watched_.Observe(frame); }
  const std::vector<std::string>& surface_variable_names() const override {
    return watched_.surface_variable_names();
  }
  std::span<const double> surface_values() const override { return watched_.surface_values(); }
  const std::optional<perception::ChangeNotice>& notice() const override {
    return watched_.notice();
  }
  int64_t frames() const override { return watched_.frames(); }
  std::string Describe() const override {
    std::string objects;
    for (const auto& o : perceiver_->objects()) objects += (objects.empty() ? "" : ", ") + o.name;
    std::string surface;
    for (const auto& n : perceiver_->surface_variable_names()) {
      surface += (surface.empty() ? "" : " ") + n;
    }
    return fmt::format("background of {} pixels; objects {}; surface variables {}",
                       perceiver_->background().CountOn(), objects, surface);
  }

 private:
  std::unique_ptr<perception::LearnedPerceiver> perceiver_;
  perception::WatchedPerceiver watched_;
};

// One bootstrapped representation: the perceiver, the environment seen through it, the
// learner over its derived variables, and the kept set its refinement starts from (empty:
// plain leave-one-in).
struct Representation {
  std::unique_ptr<WatchingPerceiver> perceiver;
  std::unique_ptr<learning::PerceivedWorld> env;
  std::unique_ptr<learning::QualitativeAgent> agent;
  std::vector<std::string> base;
};

// The indices of `names` among `agent`'s derived variables (each must be one).
std::vector<int> Indices(const learning::QualitativeAgent& agent,
                         const std::vector<std::string>& names) {
  std::vector<int> indices;
  const auto& all = agent.derived().names();
  for (const std::string& n : names) {
    const auto at = std::find(all.begin(), all.end(), n);
    P2P_CHECK(at != all.end());
    indices.push_back(static_cast<int>(at - all.begin()));
  }
  return indices;
}

// What still holds of `old` in `next` (docs/agent.md section 12): the kept set of old's
// refinement (or, unrefined, the kept set it started from) as far as it persists. When there
// is one, next starts with it and its new variables enabled; the persisting variables old's
// refinement removed stay disabled.
void KeepWhatHeld(const Representation& old, bool old_refined,
                  const learning::WeightTransfer& transfer, Representation& next) {
  const std::vector<std::string> held = old_refined ? old.agent->VariablesInUse() : old.base;
  const auto& names = next.agent->derived().names();
  for (const std::string& n : names) {
    if (std::find(held.begin(), held.end(), n) != held.end()) next.base.push_back(n);
  }
  if (next.base.empty()) return;
  std::vector<std::string> enabled = next.base;
  enabled.insert(enabled.end(), transfer.added.begin(), transfer.added.end());
  std::vector<int> indices = Indices(*next.agent, enabled);
  std::sort(indices.begin(), indices.end());
  next.agent->EnableOnly(indices);
}

std::string Joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

Representation Build(PixelWorld& world, std::unique_ptr<WatchingPerceiver> perceiver,
                     uint64_t policy_seed) {
  Representation r;
  r.perceiver = std::move(perceiver);
  r.env = std::make_unique<learning::PerceivedWorld>(world, r.perceiver.get());
  r.agent = std::make_unique<learning::QualitativeAgent>(r.perceiver->surface_variable_names(),
                                                         policy_seed);
  return r;
}

}  // namespace

Bootstrapper PerceptionBootstrapper(const TrialSpec& spec) {
  return [spec](PixelWorld& world, int round) -> p2p::Result<std::unique_ptr<WatchingPerceiver>> {
    perception::PerceptionConfig config = spec.perception;
    const auto n = static_cast<uint64_t>(round);
    p2p::Rng babble(round == 0 ? p2p::DeriveSeed(spec.agent_seed, "perception")
                               : p2p::DeriveSeed(spec.agent_seed, "perception", n));
    if (round > 0) config.count_instances = true;
    auto learned = perception::LearnPerception(world, babble, config);
    if (!learned.ok()) return learned.status();
    return std::unique_ptr<WatchingPerceiver>(
        std::make_unique<PixelPerceiver>(std::move(learned).value(), spec.detector));
  };
}

p2p::Result<TrialResult> RunIteratingTrial(PixelWorld& world, const TrialSpec& spec,
                                           const Bootstrapper& bootstrap,
                                           const EpisodeCallback& on_episode,
                                           const BeforeEpisode& before_episode) {
  P2P_CHECK(spec.kind == AgentKind::kIterating || spec.kind == AgentKind::kScratch ||
            spec.kind == AgentKind::kTruth);
  if (auto s = spec.detector.Validate(); !s.ok()) return s;
  if (spec.max_rebootstraps < 0) return p2p::InvalidArgument("max_rebootstraps must be >= 0");
  const bool carry = spec.kind != AgentKind::kScratch;
  const uint64_t evaluation_root = p2p::DeriveSeed(spec.agent_seed, "evaluation");

  auto first = bootstrap(world, 0);
  if (!first.ok()) return first.status();
  Representation rep =
      Build(world, std::move(first).value(), p2p::DeriveSeed(spec.agent_seed, "policy"));

  TrialResult result;
  result.episodes.reserve(static_cast<size_t>(spec.episodes));
  bool refined = false;
  int refinements = 0;
  int rebootstraps = 0;
  // Frames seen before the world changed: the watched perceiver's count then, over every
  // representation so far (-1 while the world has not changed).
  int64_t frames_before_change = -1;
  int64_t frames_of_past_representations = 0;
  bool notice_handled = false;
  for (int episode = 1; episode <= spec.episodes; ++episode) {
    if (before_episode) {
      auto changed = before_episode(episode);
      if (!changed.ok()) return changed.status();
      if (*changed) {
        frames_before_change = frames_of_past_representations + rep.perceiver->frames();
        result.events.push_back(
            {episode,
             -1,
             "world-changed",
             -1,
             fmt::format("the world changed from this episode on (the agent is not told)"),
             {},
             {},
             {}});
      }
    }
    std::vector<std::string> variables = rep.agent->VariablesInUse();
    auto stats = learning::RunEpisode(*rep.env, *rep.agent);
    if (!stats.ok()) return stats.status();
    EpisodeRecord record{*stats, episode, std::move(variables)};
    const learning::RefinementReport* refined_now = nullptr;
    std::optional<learning::RefinementReport> report_now;
    if (learning::ShouldRefine(stats->hits, refined, spec.refinement)) {
      const uint64_t seed = refinements == 0 ? evaluation_root
                                             : p2p::DeriveSeed(evaluation_root, "round",
                                                               static_cast<uint64_t>(refinements));
      auto report =
          rep.base.empty()
              ? learning::Refine(*rep.env, *rep.agent, learning::RefinementMethod::kLeaveOneIn,
                                 spec.refinement, seed)
              : learning::RefineFrom(*rep.env, *rep.agent, Indices(*rep.agent, rep.base),
                                     spec.refinement, seed);
      if (!report.ok()) return report.status();
      refined = true;
      std::vector<std::string> removed;
      for (const auto& c : report->contributions) {
        if (!c.kept) removed.push_back(c.variable);
      }
      std::string what;
      if (rep.base.empty()) {
        what = fmt::format("leave-one-in over {} variables, {} evaluation episodes{}",
                           report->contributions.size(), report->evaluation_episodes,
                           report->kept_all_fallback ? "; every variable would go: all kept" : "");
      } else {
        std::vector<std::string> admitted;
        for (const auto& c : report->contributions) {
          if (c.kept) admitted.push_back(c.variable);
        }
        what = fmt::format(
            "leave-one-in from the kept set {} ({:.2f} hits alone{}), {} evaluation episodes; "
            "{}",
            Joined(report->base), report->base_mean_hits,
            report->contributions.empty() ? ", the threshold: nothing else evaluated" : "",
            report->evaluation_episodes,
            report->contributions.empty()
                ? "kept as it is"
                : fmt::format("{} evaluated with it, {} admitted{}", report->contributions.size(),
                              admitted.size(), admitted.empty() ? "" : ": " + Joined(admitted)));
      }
      result.events.push_back({episode, -1, "refined", -1, what, report->kept, {}, removed});
      if (refinements == 0) {
        result.refinement = TrialRefinement{episode, *report};
        refined_now = &result.refinement->report;
      } else {
        report_now = std::move(report).value();
        refined_now = &*report_now;
      }
      ++refinements;
    }
    if (on_episode) on_episode(record, refined_now);
    result.episodes.push_back(std::move(record));

    const auto& notice = rep.perceiver->notice();
    if (!notice || notice_handled) continue;
    const int64_t seen = frames_of_past_representations + notice->frame;
    result.events.push_back(
        {episode,
         notice->episode_frame,
         "noticed",
         frames_before_change >= 0 ? seen - frames_before_change : -1,
         fmt::format("{}: {}", perception::ChangeSignalName(notice->signal), notice->what),
         {},
         {},
         {}});
    if (rebootstraps >= spec.max_rebootstraps) {
      result.events.push_back(
          {episode,
           -1,
           "ignored",
           -1,
           fmt::format("already bootstrapped {} times, the most a trial may", rebootstraps),
           {},
           {},
           {}});
      notice_handled = true;
      continue;
    }
    ++rebootstraps;
    const auto n = static_cast<uint64_t>(rebootstraps);
    auto learned = bootstrap(world, rebootstraps);
    if (!learned.ok()) {
      if (learned.status().code() != p2p::StatusCode::kFailedPrecondition) {
        return learned.status();
      }
      result.events.push_back({episode,
                               -1,
                               "bootstrap-failed",
                               -1,
                               learned.status().message() + "; the old representation stays",
                               {},
                               {},
                               {}});
      // The notice stands for the old representation: it is not acted on again.
      notice_handled = true;
      continue;
    }
    Representation next =
        Build(world, std::move(learned).value(), p2p::DeriveSeed(spec.agent_seed, "policy", n));
    const learning::WeightTransfer transfer =
        carry ? learning::CarryWeights(*rep.agent, *next.agent)
              : learning::CompareVariables(*rep.agent, *next.agent);
    if (carry) KeepWhatHeld(rep, refined, transfer, next);
    result.events.push_back(
        {episode, -1, "bootstrapped", -1,
         fmt::format("bootstrap {}: {}; {} derived variables, {} kept{}, {} added, {} dropped; "
                     "refinement re-armed{}",
                     rebootstraps, next.perceiver->Describe(), next.agent->num_variables(),
                     transfer.kept.size(), carry ? " with their weights" : " (weights from zero)",
                     transfer.added.size(), transfer.dropped.size(),
                     next.base.empty()
                         ? ""
                         : fmt::format(", from the kept set {} (enabled with the {} added)",
                                       Joined(next.base), transfer.added.size())),
         transfer.kept, transfer.added, transfer.dropped});
    frames_of_past_representations += rep.perceiver->frames();
    rep = std::move(next);
    refined = false;
  }
  return result;
}

}  // namespace bootstrap::runtime
