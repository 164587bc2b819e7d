#include "agent/runtime/tick_executor.h"

#include <algorithm>
#include <utility>

#include "pong/common/check.h"

namespace bootstrap::runtime {

void ItemByItemExecutor::Execute(std::span<TickItem> items) {
  p2p::Status lost;
  for (TickItem& item : items) {
    if (!lost.ok()) {
      item.status = lost;
      continue;
    }
    item.status = item.kind == TickItem::Kind::kReset
                      ? client_.Reset(item.world_id, item.seed, *item.out)
                      : client_.Step(item.world_id, item.action, *item.out);
    if (item.status.code() == p2p::StatusCode::kUnavailable) lost = item.status;
  }
}

BatchExecutor::BatchExecutor(pong::client::Client& client, size_t max_items)
    : client_(client), max_items_(max_items) {
  P2P_CHECK_MSG(max_items_ >= 1, "a batch carries at least one item");
}

void BatchExecutor::Execute(std::span<TickItem> items) {
  p2p::Status lost;
  for (size_t first = 0; first < items.size(); first += max_items_) {
    const std::span<TickItem> request =
        items.subspan(first, std::min(max_items_, items.size() - first));
    if (!lost.ok()) {
      for (TickItem& item : request) item.status = lost;
      continue;
    }
    batch_.clear();
    for (const TickItem& item : request) {
      batch_.push_back(item.kind == TickItem::Kind::kReset
                           ? pong::client::BatchItem::Reset(item.world_id, item.seed)
                           : pong::client::BatchItem::Step(item.world_id, item.action));
    }
    const p2p::Status sent = client_.RunBatch(batch_, results_);
    if (sent.code() == p2p::StatusCode::kUnavailable) lost = sent;
    for (size_t i = 0; i < request.size(); ++i) {
      TickItem& item = request[i];
      if (!sent.ok()) {
        item.status = sent;
        continue;
      }
      item.status = results_[i].status;
      // The trial's observation takes the decoded frame; the result keeps the trial's old
      // buffer for the next batch, so no frame storage is allocated or copied.
      if (item.status.ok()) std::swap(*item.out, results_[i].observation);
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
