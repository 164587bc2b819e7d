#include "client/src/batch_codec.h"

#include <fmt/format.h>

#include "pong/client/server_error.h"
#include "pong/v1/action_codec.h"

namespace pong::client {
namespace {

p2p::Status Malformed(std::string what) {
  return {p2p::StatusCode::kDataLoss, fmt::format("batch reply is malformed: {}", what)};
}

}  // namespace

void EncodeBatch(std::span<const BatchItem> items, const FrameCache& frames,
                 pong::v1::Request& request) {
  auto* wire = request.mutable_batch()->mutable_items();
  const int n = static_cast<int>(items.size());
  while (wire->size() > n) wire->RemoveLast();
  while (wire->size() < n) wire->Add();
  for (int i = 0; i < n; ++i) {
    const BatchItem& item = items[static_cast<size_t>(i)];
    pong::v1::BatchItem& out = (*wire)[i];
    if (item.kind == BatchItem::Kind::kStep) {
      auto* step = out.mutable_step();
      step->set_world_id(item.world_id);
      step->set_action(pong::v1::ActionToProto(item.action));
      step->set_full_frame(frames.WantsFullFrame(item.world_id));
    } else {
      auto* reset = out.mutable_reset();
      reset->set_world_id(item.world_id);
      if (item.seed) {
        reset->set_seed(*item.seed);
      } else {
        reset->clear_seed();
      }
    }
  }
}

p2p::Status TakeBatchReply(pong::v1::BatchReply& batch, std::span<const uint64_t> worlds,
                           FrameCache& frames, std::vector<BatchResult>& results) {
  const size_t items = worlds.size();
  if (static_cast<size_t>(batch.results_size()) != items) {
    return Malformed(fmt::format("{} results for {} items", batch.results_size(), items));
  }
  results.resize(items);
  for (size_t i = 0; i < items; ++i) {
    pong::v1::BatchResult& wire = *batch.mutable_results(static_cast<int>(i));
    BatchResult& result = results[i];
    if (wire.has_error()) {
      result.status = StatusFromError(wire.error());
    } else if (wire.has_observation()) {
      result.status = frames.Take(*wire.mutable_observation(), result.observation);
    } else {
      result.status =
          Malformed(fmt::format("result {} holds neither an error nor an observation", i));
    }
    if (!result.status.ok()) frames.Forget(worlds[i]);
  }
  return p2p::Status::Ok();
}

}  // namespace pong::client
