#include "agent/runtime/tick_executor.h"

#include <algorithm>
#include <utility>

#include "pong/common/check.h"

namespace bootstrap::runtime {

void ItemByItemExecutor::Execute(std::span<const pong::client::BatchItem> items,
                                 std::span<pong::client::BatchResult> results) {
  P2P_CHECK_MSG(results.size() == items.size(), "one result per item");
  p2p::Status lost;
  for (size_t i = 0; i < items.size(); ++i) {
    const pong::client::BatchItem& item = items[i];
    pong::client::BatchResult& result = results[i];
    if (!lost.ok()) {
      result.status = lost;
      continue;
    }
    result.status = item.kind == pong::client::BatchItem::Kind::kReset
                        ? client_.Reset(item.world_id, item.seed, result.observation)
                        : client_.Step(item.world_id, item.action, result.observation);
    if (result.status.code() == p2p::StatusCode::kUnavailable) lost = result.status;
  }
}

BatchExecutor::BatchExecutor(pong::client::Client& client, size_t max_items)
    : client_(client), max_items_(max_items) {
  P2P_CHECK_MSG(max_items_ >= 1, "a batch carries at least one item");
}

void BatchExecutor::Execute(std::span<const pong::client::BatchItem> items,
                            std::span<pong::client::BatchResult> results) {
  P2P_CHECK_MSG(results.size() == items.size(), "one result per item");
  p2p::Status lost;
  for (size_t first = 0; first < items.size(); first += max_items_) {
    const size_t count = std::min(max_items_, items.size() - first);
    const std::span<pong::client::BatchResult> out = results.subspan(first, count);
    if (!lost.ok()) {
      for (pong::client::BatchResult& result : out) result.status = lost;
      continue;
    }
    const p2p::Status sent = client_.RunBatch(items.subspan(first, count), results_);
    if (sent.code() == p2p::StatusCode::kUnavailable) lost = sent;
    for (size_t i = 0; i < count; ++i) {
      if (!sent.ok()) {
        out[i].status = sent;
        continue;
      }
      out[i].status = std::move(results_[i].status);
      // The tick's result takes the decoded frame; results_ keeps the tick's old buffer for
      // the next request, so no frame storage is allocated or copied.
      if (out[i].status.ok()) std::swap(out[i].observation, results_[i].observation);
    }
  }
}

bool ServerTakesBatches(const pong::client::Client& client) {
  const auto& info = client.server_info();
  return info.max_batch_items() >= 1 &&
         std::find(info.capabilities().begin(), info.capabilities().end(), "batch") !=
             info.capabilities().end();
}

std::unique_ptr<TickExecutor> MakeTickExecutor(pong::client::Client& client, bool batches) {
  if (batches && ServerTakesBatches(client)) {
    return std::make_unique<BatchExecutor>(client, client.server_info().max_batch_items());
  }
  return std::make_unique<ItemByItemExecutor>(client);
}

}  // namespace bootstrap::runtime
