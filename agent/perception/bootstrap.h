#pragma once

// LearnPerception: the agent's learning period over a live world (paper section II.A, SPEC
// section 3 steps 1-3), through the client only: frames in, actions out.
//
// It resets the world, babbles (babbler.h) for config.background_steps frames to learn the
// per-pixel mode, then for config.tracking_steps frames to form trackers and split static and
// dynamic percepts (perception_learner.h), resetting the world whenever an episode ends, and
// returns the ready perceiver. On the default config that is 3,500 steps, about a second
// against a local server.

#include <cstdint>
#include <memory>

#include "agent/core/perceiver.h"
#include "agent/perception/learned_perceiver.h"
#include "agent/perception/perception_config.h"
#include "client/client.h"
#include "common/rng.h"
#include "common/status.h"

namespace bootstrap::perception {

// What the learning period needs of a world: start an episode, act, see frames. The client
// overloads below adapt a pong-server world; tests adapt an in-process world.
class BabblingWorld {
 public:
  virtual ~BabblingWorld() = default;
  // Starts an episode and fills `frame` with its first frame.
  virtual p2p::Status Reset(p2p::BitFrame& frame) = 0;
  // Takes `action`, fills `frame` with the next frame and says whether the episode is over.
  virtual p2p::Status Step(pong::client::Action action, p2p::BitFrame& frame,
                           bool& episode_over) = 0;
};

// Runs the learning period on `world` (see the file comment), drawing the babbling from
// `rng`. Errors: kInvalidArgument for a bad config or a frame size that changes; the world's
// Status when it fails; kFailedPrecondition when no persistent object was found.
p2p::Result<std::unique_ptr<LearnedPerceiver>> LearnPerceptionModel(
    BabblingWorld& world, p2p::Rng& rng, const PerceptionConfig& config = {});

// Runs the learning period on world `world_id` (created by the caller on `client`), drawing
// the babbling from `rng`. Errors: kInvalidArgument for a bad config; the client's Status when
// the server fails; kFailedPrecondition when no persistent object was found. On return the
// world is mid-episode in an arbitrary state: Reset it and call BeginEpisode() before use.
p2p::Result<std::unique_ptr<Perceiver>> LearnPerception(pong::client::Client& client,
                                                        uint64_t world_id, p2p::Rng& rng,
                                                        const PerceptionConfig& config = {});

// The same, returning the concrete perceiver with the learned background and object models
// (for reports and tests).
p2p::Result<std::unique_ptr<LearnedPerceiver>> LearnPerceptionModel(
    pong::client::Client& client, uint64_t world_id, p2p::Rng& rng,
    const PerceptionConfig& config = {});

}  // namespace bootstrap::perception
