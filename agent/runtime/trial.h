#pragma once

// One trial: a fresh bootstrapping agent (or a baseline) plays `episodes` episodes in a fresh
// world and reports per-episode results. This is the unit of work of `bootstrap-agent train`
// and of every experiment (agent/experiment), which runs many trials.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "agent/core/episode_record.h"
#include "agent/learning/refinement.h"
#include "agent/learning/variable.h"
#include "agent/perception/change_detector.h"
#include "agent/perception/perception_config.h"
#include "agent/runtime/step_channel.h"
#include "agent/runtime/trial_recorder.h"
#include "agent/runtime/watching_perceiver.h"
#include "agent/runtime/world_overrides.h"
#include "pong/client/client.h"
#include "pong/common/status.h"

namespace bootstrap::telemetry {
class TelemetryPublisher;
class FrameSink;
}  // namespace bootstrap::telemetry

namespace bootstrap::runtime {

// Which agent a trial runs. Names (kAgentKindNames) in brackets.
enum class AgentKind {
  kRandom,          // [random] motor babbling, uniform random actions
  kFull,            // [full] Sarsa(lambda) over all qualitative derived variables (Table II)
  kLeaveOneIn,      // [loi] full, refined by leave-one-in at the reward threshold
  kLeaveOneOut,     // [loo] full, refined by leave-one-out at the reward threshold
  kQualDerived,     // [qual-derived] Sarsa(lambda) over the qualitative y_paddle - y_puck alone
  kTileDerived,     // [tile-derived] tile coding over y_paddle - y_puck
  kTileSurface,     // [tile-surface] tile coding over (y_puck, y_paddle)
  kSingleVariable,  // [single] one qualitative variable alone, named by TrialSpec::variable
  kLandmarks,       // [landmarks] full, its variables learning landmarks besides 0
  // [iterating] loi with representation iteration: on a noticed change it bootstraps again
  // and carries the weights of the derived variables that persist (iterating_trial.h)
  kIterating,
  // [scratch] the same, but every representation it bootstraps starts from zero weights
  kScratch,
  // [truth] the upper reference of experiment iteration: iterating over the true surface
  // variables that TrialSpec::reference_perception gives (no learning period, no detector)
  kTruth,
};

// Each kind once with its name: the command line's agent names and the experiment manifest's
// kinds (a manifest written today must parse the same tomorrow: never rename one).
inline constexpr std::array<std::pair<AgentKind, std::string_view>, 12> kAgentKindNames = {{
    {AgentKind::kRandom, "random"},
    {AgentKind::kFull, "full"},
    {AgentKind::kLeaveOneIn, "loi"},
    {AgentKind::kLeaveOneOut, "loo"},
    {AgentKind::kQualDerived, "qual-derived"},
    {AgentKind::kTileDerived, "tile-derived"},
    {AgentKind::kTileSurface, "tile-surface"},
    {AgentKind::kSingleVariable, "single"},
    {AgentKind::kLandmarks, "landmarks"},
    {AgentKind::kIterating, "iterating"},
    {AgentKind::kScratch, "scratch"},
    {AgentKind::kTruth, "truth"},
}};

struct TrialSpec {
  AgentKind kind = AgentKind::kFull;
  int episodes = 30;
  uint64_t world_seed = 1;  // seeds the world (CreateWorld)
  uint64_t agent_seed = 1;  // seeds every stochastic part of the agent
  // kSingleVariable only: a derived variable, e.g. y_l - y_p (learning::ParseVariable reads
  // it from text).
  std::optional<learning::Variable> variable;
  WorldOverrides world_overrides;  // unset fields = server defaults
  // How the world's frames travel (CreateWorld's encoding): PACKED_BITS, ROW_RUNS (18x
  // smaller, for a server over a network) or ROW_DELTA (the rows that changed since the
  // world's previous frame, drawn by the client onto it). The client decodes each to the same
  // frame, so the result does not depend on it.
  pong::v1::FrameEncoding frames = pong::v1::FRAME_ENCODING_PACKED_BITS;
  // kLeaveOneIn / kLeaveOneOut only: threshold (5 hits), evaluation episodes per variable and
  // the readings of refinement (refinement.h).
  learning::RefinementConfig refinement;
  // The learning period and trackers (every agent but kRandom, which perceives nothing).
  perception::PerceptionConfig perception;
  // A change of the world (docs/world.md, "Scheduled changes") from learning episode
  // `change->episode()` on, or none. The world counts every reset as an episode (the learning
  // period's and refinement's evaluation episodes too), so the trial does not schedule it in
  // its first world: at the reset that starts that learning episode it moves to a second
  // world, created with the change at its first episode and the seed
  // DeriveSeed(world_seed, "changed"), and plays on there. The agent is not told: it sees
  // only the frames.
  std::optional<pong::v1::ScheduledChange> change;
  // kIterating and kScratch: when a change is noticed (perception/change_detector.h), and at
  // most how many times a trial bootstraps again.
  perception::ChangeDetectorConfig detector;
  int max_rebootstraps = 3;
  // kTruth only: the perceivers of its representations, round 0 the first, on `client`'s
  // world `world()` (the trial's current world, which moves at the change). Borrowed
  // from the experiment; the agent's libraries never build one.
  std::function<p2p::Result<std::unique_ptr<WatchingPerceiver>>(
      pong::client::Client& client, const std::function<uint64_t()>& world, int round)>
      reference_perception;
  // Qualitative agents only (full, loi, loo, qual-derived, single); empty = none. Sarsa
  // weights file (sarsa_lambda.h format) loaded before the first episode, and the weights
  // saved to after the last one. Tile coding weights are not portable (the tile table is
  // filled in visiting order), so other kinds reject these with kInvalidArgument.
  std::string load_weights;
  std::string save_weights;
  // Where the trial publishes what it perceives each frame (--telemetry; agent/telemetry),
  // or null. Borrowed; it does not change the trial's result.
  telemetry::TelemetryPublisher* telemetry = nullptr;
  // The trial's second telemetry topic in an experiment, "trial/<k>/agent/<a>/"; empty = the
  // world's topic only.
  std::string telemetry_trial;
  // What receives each frame the agent perceives in its episodes (the learning period's
  // babbling is not perceived yet), from the stand-ins of --telemetry (agent/telemetry), e.g.
  // --record-dataset's recorder; or null. Borrowed; it does not change the trial's result.
  // Iterating kinds (kIterating, kScratch, kTruth) and kRandom have no telemetry and give it
  // nothing.
  telemetry::FrameSink* perceived = nullptr;
  // Records the trial (an experiment's --record-dataset, trial_recorder.h), or null: RunTrial
  // sends its calls through the recorder's channel and makes it the perceived frames' sink.
  // Shared by the copies of the spec (a rerun begins it again); it does not change the result.
  std::shared_ptr<TrialRecorder> recorder;
};

// One decision of representation iteration (kIterating, kScratch) or of the landmark learner
// (kLandmarks), for a person to see why
// the agent did what it did: what was noticed, at which step, what was added or dropped.
struct TrialEvent {
  int episode = 0;  // the learning episode (1-based) in which, or after which, it happened
  int step = -1;    // the step of that episode (0 = its reset frame); -1 = after the episode
  // "world-changed" (the trial moved to the changed world: the experimenter's act, which the
  // agent is not told), "noticed", "bootstrapped", "bootstrap-failed", "refined", "ignored";
  // kLandmarks: "landmark" (a landmark learned after the episode; `added` names its variable)
  std::string kind;
  // Frames the agent saw since the world changed (its reset frames included), at a notice;
  // -1 before the change or for other events.
  int64_t frames_since_change = -1;
  std::string what;                  // in words
  std::vector<std::string> kept;     // derived variables kept (with their weights, iterating)
  std::vector<std::string> added;    // derived variables added
  std::vector<std::string> dropped;  // derived variables dropped

  friend bool operator==(const TrialEvent&, const TrialEvent&) = default;
};

// Refinement (loi/loo): the report, and the learning episode whose hits triggered it. The
// episodes after it use report.kept.
struct TrialRefinement {
  int after_episode = 0;  // 1-based
  learning::RefinementReport report;

  friend bool operator==(const TrialRefinement&, const TrialRefinement&) = default;
};

// What a trial reports: one record per learning episode, in order, and the refinement when
// one happened (at most one per trial). Two results are equal when every field is, bit for
// bit: a trial is a pure function of its spec, so a rerun must compare equal.
struct TrialResult {
  std::vector<EpisodeRecord> episodes;
  std::optional<TrialRefinement> refinement;  // the first refinement
  std::vector<TrialEvent> events;  // kIterating, kScratch, kTruth, kLandmarks; else empty

  friend bool operator==(const TrialResult&, const TrialResult&) = default;
};

// Called after each learning episode, e.g. to print a line; may be empty. `refinement` is the
// report of the refinement this episode triggered, null on every other episode; both are
// borrowed for the call.
using EpisodeCallback =
    std::function<void(const EpisodeRecord& record, const learning::RefinementReport* refinement)>;

// Runs one trial on `client` (creating and closing its own world). Errors (server gone, bad
// variable name) come back as a Status; no partial trial is reported as complete.
//
// kUnavailable means exactly that the trial lost its server (LostServer below): a call got no
// reply within the client's timeout, or the server no longer knows the trial's world
// (kNotFound for it: the server restarted, or dropped the world). The world is then left to
// the server (there is no one to close it with); since a trial is a pure function of its
// spec, rerunning it from the spec, on that server once it answers again or on another one,
// gives the same result. Every other error is the trial's own and a rerun would repeat it.
//
// Steps: CreateWorld(ToProto(spec.world_overrides), spec.world_seed, spec.frames); perception's
// learning period (LearnPerception, skipped for kRandom); then spec.episodes learning episodes of
// the agent, each on a fresh Reset; refinement (loi/loo) after the first episode reaching
// spec.refinement.threshold_hits, its greedy evaluation episodes run in the same world and
// are not reported (with spec.refinement.evaluation_counts_as_episodes they are, as the
// episodes that follow the triggering one, in place of as many learning episodes); CloseWorld.
// Seeds: the perception's babbling Rng is seeded with DeriveSeed(agent_seed, "perception"), the
// agent's (tie-breaking or random actions) with DeriveSeed(agent_seed, "policy"), refinement's
// evaluation episodes reseed the world under DeriveSeed(agent_seed, "evaluation") (refinement.h);
// so a trial is a pure function of the spec and the server's world implementation. Per step nothing
// is allocated.
p2p::Result<TrialResult> RunTrial(pong::client::Client& client, const TrialSpec& spec,
                                  const EpisodeCallback& on_episode = {});
// The same with the world created and closed on `client` but every Reset and Step sent
// through `steps` (e.g. a fiber's channel that batches them with other trials' calls,
// interleaved_trial_worker.h). The result is the same whatever the channel.
p2p::Result<TrialResult> RunTrial(pong::client::Client& client, StepChannel& steps,
                                  const TrialSpec& spec, const EpisodeCallback& on_episode = {});

// Whether `status`, a RunTrial error, says the trial lost its server (see RunTrial).
bool LostServer(const p2p::Status& status);

// Parses an agent name of kAgentKindNames ("random", "full", "loi", ...) to its AgentKind;
// kInvalidArgument listing the names otherwise.
p2p::Result<AgentKind> ParseAgentKind(const std::string& name);
// The name of `kind` in kAgentKindNames.
std::string AgentKindName(AgentKind kind);

}  // namespace bootstrap::runtime
