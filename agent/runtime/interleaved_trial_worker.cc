#include "agent/runtime/interleaved_trial_worker.h"

#include <deque>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <boost/context/fiber.hpp>
#include <boost/context/protected_fixedsize_stack.hpp>

#include "pong/common/check.h"

namespace bootstrap::runtime {

namespace ctx = boost::context;

// A trial to run, and how often it was lost with its server so far.
struct TrialRun {
  TrialTask task;
  int reruns = 0;
};

// One place for a trial: its fiber and the call it posted. The fiber's StepChannel is the
// slot itself: Reset and Step fill `item` and `out` and switch back to the worker, which
// resumes the fiber once the tick has set `status` (and *out).
struct InterleavedTrialWorker::Slot final : StepChannel {
  ctx::fiber fiber;              // the trial, suspended in a call; empty when the slot is free
  ctx::fiber worker;             // while the fiber runs: the worker's context to switch back to
  pong::client::BatchItem item;  // the call posted
  pong::client::Observation* out = nullptr;  // where its observation goes, when status is ok
  p2p::Status status;                        // its outcome, set by the worker
  std::optional<TrialRun> run;               // the trial in the slot, until it finishes
  std::optional<p2p::Status> lost;           // set when the trial ended by losing its server

  p2p::Status Reset(uint64_t world_id, std::optional<uint64_t> seed,
                    pong::client::Observation& observation) override {
    item = pong::client::BatchItem::Reset(world_id, seed);
    return Post(observation);
  }
  p2p::Status Step(uint64_t world_id, pong::client::Action action,
                   pong::client::Observation& observation) override {
    item = pong::client::BatchItem::Step(world_id, action);
    return Post(observation);
  }

 private:
  p2p::Status Post(pong::client::Observation& observation) {
    out = &observation;
    worker = std::move(worker).resume();
    return status;
  }
};

InterleavedTrialWorker::InterleavedTrialWorker(ServerFailover servers, InterleaveOptions options)
    : servers_(std::move(servers)),
      options_(options),
      executor_(MakeTickExecutor(servers_.client(), options_.batches)) {
  P2P_CHECK_MSG(options_.trials >= 1, "an interleaved worker runs at least one trial at once");
}

InterleavedTrialWorker::~InterleavedTrialWorker() = default;

void InterleavedTrialWorker::Run(const NextTrial& next, const EpisodeCallback& on_episode,
                                 const ServerLog& log) {
  const auto say = [&log](const std::string& line) {
    if (log) log(line);
  };
  std::vector<Slot> slots(static_cast<size_t>(options_.trials));
  std::vector<pong::client::BatchItem> tick;
  // The tick's outcomes, one per slot, each result's observation storage kept across ticks.
  std::vector<pong::client::BatchResult> results(slots.size());
  std::vector<Slot*> posted;  // posted[i] posted tick[i]
  tick.reserve(slots.size());
  posted.reserve(slots.size());
  std::deque<TrialRun> reruns;  // trials lost with their server, run before any new one
  std::vector<TrialRun> lost;   // the trials in flight when the server was lost
  bool more = true;             // `next` may still have trials
  const auto take = [&]() -> std::optional<TrialRun> {
    if (!reruns.empty()) {
      TrialRun run = std::move(reruns.front());
      reruns.pop_front();
      return run;
    }
    if (!more) return std::nullopt;
    std::optional<TrialTask> task = next();
    if (!task) {
      more = false;
      return std::nullopt;
    }
    return TrialRun{std::move(*task)};
  };
  const auto start = [&](Slot& slot) {
    return ctx::fiber(std::allocator_arg, ctx::protected_fixedsize_stack(options_.stack_bytes),
                      [this, &slot, &on_episode](ctx::fiber&& worker) {
                        slot.worker = std::move(worker);
                        auto result =
                            RunTrial(servers_.client(), slot, slot.run->task.spec, on_episode);
                        if (!result.ok() && LostServer(result.status())) {
                          slot.lost = result.status();
                        } else {
                          slot.run->task.finish(std::move(result));
                          slot.run.reset();
                        }
                        return std::move(slot.worker);
                      });
  };
  // A slot whose fiber ended: a trial lost with the server joins `lost`.
  const auto collect = [&lost](Slot& slot) {
    if (!slot.lost) return;
    lost.push_back(std::move(*slot.run));
    slot.run.reset();
    slot.lost.reset();
  };
  while (true) {
    tick.clear();
    posted.clear();
    std::optional<p2p::Status> loss;
    for (Slot& slot : slots) {
      while (!loss) {
        if (!slot.fiber) {
          std::optional<TrialRun> run = take();
          if (!run) break;
          slot.run = std::move(run);
          slot.fiber = start(slot);
        }
        slot.fiber = std::move(slot.fiber).resume();
        if (slot.fiber) {  // suspended in a call: it belongs to this tick
          tick.push_back(slot.item);
          posted.push_back(&slot);
          break;
        }
        if (slot.lost) loss = *slot.lost;
        collect(slot);
      }
    }
    if (!loss) {
      if (tick.empty()) return;
      const std::span<pong::client::BatchResult> outcomes = std::span(results).first(tick.size());
      executor_->Execute(tick, outcomes);
      for (const pong::client::BatchResult& result : outcomes) {
        if (LostServer(result.status)) {
          loss = result.status;
          break;
        }
      }
      if (!loss) {
        for (size_t i = 0; i < tick.size(); ++i) {
          Slot& slot = *posted[i];
          slot.status = std::move(outcomes[i].status);
          // The trial's observation takes the decoded frame, the result keeps the trial's old
          // buffer for the next tick: no frame storage is allocated or copied.
          if (slot.status.ok()) std::swap(*slot.out, outcomes[i].observation);
        }
        continue;
      }
    }
    // The server is lost, so is the whole tick: every trial in flight on the connection is
    // told so in its pending call and ends, to run again from its spec.
    for (Slot& slot : slots) {
      while (slot.fiber) {
        slot.status = *loss;
        slot.fiber = std::move(slot.fiber).resume();
      }
      collect(slot);
    }
    const std::string endpoint = servers_.endpoint();
    for (const TrialRun& run : lost) {
      say(fmt::format("server lost: {} on {}: {}", run.task.name, endpoint, loss->message()));
    }
    executor_.reset();  // it borrows the client that Reconnect replaces
    const p2p::Status back = servers_.Reconnect(log);
    if (back.ok()) executor_ = MakeTickExecutor(servers_.client(), options_.batches);
    for (TrialRun& run : lost) {
      if (back.ok() && run.reruns < servers_.policy().max_reruns) {
        say(fmt::format("rerun: {} from its seeds on {}", run.task.name, servers_.endpoint()));
        ++run.reruns;
        ++reruns_;
        reruns.push_back(std::move(run));
        continue;
      }
      std::string why = loss->message();
      if (!back.ok() && servers_.waits()) why += "; " + back.message();
      if (back.ok()) {
        why += fmt::format("; lost with its server {} times, not run again", run.reruns + 1);
      }
      run.task.finish(p2p::Unavailable(std::move(why)));
    }
    lost.clear();
    if (!back.ok()) return;
  }
}

}  // namespace bootstrap::runtime
