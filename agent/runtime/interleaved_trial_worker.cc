#include "agent/runtime/interleaved_trial_worker.h"

#include <utility>
#include <vector>

#include <boost/context/fiber.hpp>
#include <boost/context/protected_fixedsize_stack.hpp>

#include "common/check.h"

namespace bootstrap::runtime {

namespace ctx = boost::context;

// One place for a trial: its fiber and the call it posted. The fiber's StepChannel is the
// slot itself: Reset and Step fill `item` and switch back to the worker, which resumes the
// fiber once the tick has set item.status (and *item.out).
struct InterleavedTrialWorker::Slot final : StepChannel {
  ctx::fiber fiber;   // the trial, suspended in a call; empty when the slot is free
  ctx::fiber worker;  // while the fiber runs: the worker's context to switch back to
  TickItem item;

  p2p::Status Reset(uint64_t world_id, std::optional<uint64_t> seed,
                    pong::client::Observation& out) override {
    item.kind = TickItem::Kind::kReset;
    item.world_id = world_id;
    item.seed = seed;
    item.out = &out;
    return Post();
  }
  p2p::Status Step(uint64_t world_id, pong::client::Action action,
                   pong::client::Observation& out) override {
    item.kind = TickItem::Kind::kStep;
    item.world_id = world_id;
    item.action = action;
    item.out = &out;
    return Post();
  }

 private:
  p2p::Status Post() {
    worker = std::move(worker).resume();
    return item.status;
  }
};

InterleavedTrialWorker::InterleavedTrialWorker(pong::client::Client client,
                                               InterleaveOptions options)
    : client_(std::move(client)),
      options_(options),
      executor_(MakeTickExecutor(client_, options_.batches)) {
  P2P_CHECK_MSG(options_.trials >= 1, "an interleaved worker runs at least one trial at once");
}

InterleavedTrialWorker::~InterleavedTrialWorker() = default;

void InterleavedTrialWorker::Run(const NextTrial& next, const EpisodeCallback& on_episode) {
  std::vector<Slot> slots(static_cast<size_t>(options_.trials));
  std::vector<TickItem> tick;
  std::vector<Slot*> posted;  // posted[i] posted tick[i]
  tick.reserve(slots.size());
  posted.reserve(slots.size());
  const auto start = [&](Slot& slot, TrialTask task) {
    return ctx::fiber(std::allocator_arg, ctx::protected_fixedsize_stack(options_.stack_bytes),
                      [this, &slot, &on_episode, task = std::move(task)](ctx::fiber&& worker) {
                        slot.worker = std::move(worker);
                        task.finish(RunTrial(client_, slot, task.spec, on_episode));
                        return std::move(slot.worker);
                      });
  };
  bool more = true;  // `next` may still have trials
  while (true) {
    tick.clear();
    posted.clear();
    for (Slot& slot : slots) {
      while (true) {
        if (!slot.fiber) {
          if (!more) break;
          std::optional<TrialTask> task = next();
          if (!task) {
            more = false;
            break;
          }
          slot.fiber = start(slot, std::move(*task));
        }
        slot.fiber = std::move(slot.fiber).resume();
        if (slot.fiber) {  // suspended in a call: it belongs to this tick
          tick.push_back(slot.item);
          posted.push_back(&slot);
          break;
        }
      }
    }
    if (tick.empty()) return;
    executor_->Execute(tick);
    for (size_t i = 0; i < tick.size(); ++i) posted[i]->item.status = std::move(tick[i].status);
  }
}

}  // namespace bootstrap::runtime
