#include "agent/runtime/tick_executor.h"

namespace bootstrap::runtime {

void ItemByItemExecutor::Execute(std::span<TickItem> items) {
  for (TickItem& item : items) {
    item.status = item.kind == TickItem::Kind::kReset
                      ? client_.Reset(item.world_id, item.seed, *item.out)
                      : client_.Step(item.world_id, item.action, *item.out);
  }
}

std::unique_ptr<TickExecutor> MakeTickExecutor(pong::client::Client& client) {
  return std::make_unique<ItemByItemExecutor>(client);
}

}  // namespace bootstrap::runtime
