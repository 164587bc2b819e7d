#pragma once

// Representation iteration (paper section IV; docs/agent.md, "Representation iteration"): the
// episodes of a kIterating or kScratch trial. The agent bootstraps as loi does (learning
// period, objects, surface and derived variables, qualitative state, Sarsa(lambda), leave-one-in
// refinement at the threshold) and watches every frame with a ChangeDetector. After an
// episode in which it noticed that its model stopped explaining the frames, it bootstraps
// again in the world as it now is: a new learning period (background, objects and their
// percepts, trackers; counting alike objects seen at once), new derived variables and
// qualitative features, and refinement re-armed. kIterating carries the weights of the
// derived variables that persist, by name (learning/weight_transfer.h), and keeps what its
// refinement kept: the new representation plays its persisting kept variables and its new
// ones, and refines again from the kept set (learning::RefineFrom); kScratch starts the new
// representation from zero weights, every variable enabled, and refines it by plain
// leave-one-in. Until the first notice both play exactly the
// episodes of loi with the same seeds. kTruth runs the same loop over the experiment's
// perceivers of the true surface variables (TrialSpec::reference_perception) and carries
// weights as kIterating. Every decision is a TrialEvent.
//
// Seeds: round 0 uses loi's (perception, policy, evaluation; trial.h); bootstrap n >= 1 babbles
// with DeriveSeed(agent_seed, "perception", n) and breaks ties with
// DeriveSeed(agent_seed, "policy", n); refinement m >= 1 (0-based) evaluates under
// DeriveSeed(DeriveSeed(agent_seed, "evaluation"), "round", m).

#include <functional>
#include <memory>

#include "agent/core/pixel_world.h"
#include "agent/runtime/trial.h"
#include "agent/runtime/watching_perceiver.h"
#include "pong/common/status.h"

namespace bootstrap::runtime {

// Called before the reset of learning episode `episode` (1-based); returns whether the world
// changed there (TrialSpec::change), so the trial can measure how long noticing took.
using BeforeEpisode = std::function<p2p::Result<bool>(int episode)>;

// Bootstraps representation `round` (0 = the first) in `world` as it is now: a perceiver
// watched for change. kFailedPrecondition when it finds nothing to perceive.
using Bootstrapper =
    std::function<p2p::Result<std::unique_ptr<WatchingPerceiver>>(PixelWorld& world, int round)>;

// The agent's own: the learning period with the seeds above (from round 1 on counting alike
// objects), watched by a ChangeDetector with spec.detector.
Bootstrapper PerceptionBootstrapper(const TrialSpec& spec);

// The whole trial of kind kIterating, kScratch or kTruth (CHECK) in `world`, its perceivers
// from `bootstrap`. Errors are the world's, or a first bootstrap that found nothing; a later
// one that fails is an event, and the agent keeps the representation it had.
p2p::Result<TrialResult> RunIteratingTrial(PixelWorld& world, const TrialSpec& spec,
                                           const Bootstrapper& bootstrap,
                                           const EpisodeCallback& on_episode,
                                           const BeforeEpisode& before_episode);

}  // namespace bootstrap::runtime
