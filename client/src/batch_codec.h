#pragma once

// The wire side of Client's batches, internal to pong::client: BatchItems written into a
// reused Batch request, and a Batch reply (a Response message, however it arrived: see
// client/src/transport.h) read into BatchResults without copying a frame.

#include <cstddef>
#include <span>
#include <vector>

#include "client/src/frame_cache.h"
#include "pong/client/batch.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

// Writes `items` into `request` as its Batch, overwriting the previous batch's items in place;
// a Step of a ROW_DELTA world of which `frames` holds nothing asks a full frame.
void EncodeBatch(std::span<const BatchItem> items, const FrameCache& frames,
                 pong::v1::Request& request);

// Reads `batch`, which must hold one result per world of `worlds` (the items' worlds), into
// `results` (resized to match): each result is its item's error or its observation, read
// through `frames` (FrameCache::Take: an unnumbered frame is taken without a copy, leaving
// `batch` the results' previous buffers for the next reply). A world whose result is an error
// holds nothing in `frames` after. The Status fails (kDataLoss) only when the reply has
// another number of results.
p2p::Status TakeBatchReply(pong::v1::BatchReply& batch, std::span<const uint64_t> worlds,
                           FrameCache& frames, std::vector<BatchResult>& results);

}  // namespace pong::client
