#pragma once

// StepChannel: how a trial's Reset and Step calls reach the server. ClientWorld (the trial's
// PixelWorld port) goes through one; LockStepChannel makes each call one round trip on the
// client, and the interleaved worker's channel (interleaved_trial_worker.h) posts the call to
// the worker's next tick, where it is sent in one batch with the other trials' calls.
//
// Both write the outcome into `out`, reusing its storage; on error `out` is unchanged.

#include <cstdint>
#include <optional>

#include "pong/client/client.h"
#include "pong/common/status.h"

namespace bootstrap::runtime {

class StepChannel {
 public:
  virtual ~StepChannel() = default;
  virtual p2p::Status Reset(uint64_t world_id, std::optional<uint64_t> seed,
                            pong::client::Observation& out) = 0;
  virtual p2p::Status Step(uint64_t world_id, pong::client::Action action,
                           pong::client::Observation& out) = 0;
};

// One blocking round trip per call on `client` (borrowed; it must outlive the channel).
class LockStepChannel final : public StepChannel {
 public:
  explicit LockStepChannel(pong::client::Client& client) : client_(client) {}

  p2p::Status Reset(uint64_t world_id, std::optional<uint64_t> seed,
                    pong::client::Observation& out) override {
    return client_.Reset(world_id, seed, out);
  }
  p2p::Status Step(uint64_t world_id, pong::client::Action action,
                   pong::client::Observation& out) override {
    return client_.Step(world_id, action, out);
  }

 private:
  pong::client::Client& client_;
};

}  // namespace bootstrap::runtime
