#pragma once

// The wire side of Client's batches, internal to pong::client: BatchItems written into a
// reused Batch request, and a Batch reply (a Response message, however it arrived: see
// client/src/transport.h) read into BatchResults without copying a frame.

#include <cstddef>
#include <span>
#include <vector>

#include "pong/client/batch.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

// Writes `items` into `request` as its Batch, overwriting the previous batch's items in place.
void EncodeBatch(std::span<const BatchItem> items, pong::v1::Request& request);

// Reads `batch`, which must hold `items` results, into `results` (resized to `items`): each
// result is its item's error or its observation, whose frame is taken without a copy
// (Observation::Take), leaving `batch` the results' previous buffers for the next reply. The
// Status fails (kDataLoss) only when the reply has another number of results.
p2p::Status TakeBatchReply(pong::v1::BatchReply& batch, size_t items,
                           std::vector<BatchResult>& results);

}  // namespace pong::client
