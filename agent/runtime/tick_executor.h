#pragma once

// TickExecutor: carries out one tick of an interleaved worker (interleaved_trial_worker.h),
// the Reset and Step calls its trials posted, one BatchItem (pong/client/batch.h) per trial,
// each on its own world. The outcome of items[i] goes to results[i], whatever the executor:
// so a trial sees the same observations whether its tick went as one batch or item by item.
//
// BatchExecutor sends the tick as one Batch request (Client::RunBatch), split into requests
// of at most the server's max_batch_items: one round trip per tick instead of one per item.
// ItemByItemExecutor sends each item as its own Reset or Step round trip: it works with every
// server, and is what servers without the "batch" capability get. Both write the same
// observations. Once a request gets no reply (kUnavailable: the server is lost), the tick's
// remaining items get that status without being sent, rather than each waiting out the
// client's timeout in turn. Executors borrow the client (it must outlive them), allocate
// nothing per tick once their buffers and the results' observations have grown to the largest
// tick, and are not thread-safe.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "pong/client/batch.h"
#include "pong/client/client.h"
#include "pong/common/status.h"

namespace bootstrap::runtime {

class TickExecutor {
 public:
  virtual ~TickExecutor() = default;
  // Carries out every item, in order, into results[i] (results.size() == items.size()): its
  // status, and when that is ok its observation, written over the result's old one (reusing
  // its storage).
  virtual void Execute(std::span<const pong::client::BatchItem> items,
                       std::span<pong::client::BatchResult> results) = 0;
};

class ItemByItemExecutor final : public TickExecutor {
 public:
  explicit ItemByItemExecutor(pong::client::Client& client) : client_(client) {}
  void Execute(std::span<const pong::client::BatchItem> items,
               std::span<pong::client::BatchResult> results) override;

 private:
  pong::client::Client& client_;
};

class BatchExecutor final : public TickExecutor {
 public:
  // Requests carry at most `max_items` (>= 1) items each.
  BatchExecutor(pong::client::Client& client, size_t max_items);
  void Execute(std::span<const pong::client::BatchItem> items,
               std::span<pong::client::BatchResult> results) override;

 private:
  pong::client::Client& client_;
  size_t max_items_;
  std::vector<pong::client::BatchResult> results_;  // one request's, reused
};

// Whether `client`'s server takes Batch requests (capability "batch", max_batch_items >= 1).
bool ServerTakesBatches(const pong::client::Client& client);

// The executor for `client`'s server: BatchExecutor when `batches` is set and the server takes
// batches, ItemByItemExecutor otherwise.
std::unique_ptr<TickExecutor> MakeTickExecutor(pong::client::Client& client, bool batches = true);

}  // namespace bootstrap::runtime
