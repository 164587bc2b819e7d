#pragma once

// Batches: many worlds reset or stepped by one request (pong.v1 Batch, capability "batch"),
// answered by one reply with one result per item, in item order. Client::RunBatch runs one;
// Client::SendBatch and Client::ReceiveBatch keep several in flight.

#include <cstdint>
#include <optional>

#include "pong/client/action.h"
#include "pong/client/observation.h"
#include "pong/common/status.h"

namespace pong::client {

// One Reset or Step of a Batch.
struct BatchItem {
  enum class Kind : uint8_t { kReset, kStep };

  static BatchItem Step(uint64_t world_id, Action action) {
    return BatchItem{Kind::kStep, world_id, action, std::nullopt};
  }
  static BatchItem Reset(uint64_t world_id, std::optional<uint64_t> seed = std::nullopt) {
    return BatchItem{Kind::kReset, world_id, Action::kSteady, seed};
  }

  Kind kind = Kind::kStep;
  uint64_t world_id = 0;
  Action action = Action::kSteady;  // a step's action
  std::optional<uint64_t> seed;     // a reset's new seed, when set
};

// One item's outcome.
struct BatchResult {
  p2p::Status status;       // the item's own error (the server's, as Client calls report it)
  Observation observation;  // valid when status.ok(); its storage is reused across calls
};

}  // namespace pong::client
