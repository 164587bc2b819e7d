#pragma once

// InterleavedTrialWorker: runs up to K trials at once on one connection, each trial's code
// sequential as in RunTrial, and sends all their pending Reset and Step calls together, one
// tick at a time. Each trial runs on a stackful fiber (Boost.Context) whose StepChannel posts
// its call and suspends; the worker resumes every runnable fiber until each has posted a call
// or finished, carries out the tick's calls with one TickExecutor call (tick_executor.h),
// and resumes the fibers with their outcomes. A trial that finishes frees its place for the
// next trial at once, within the same tick. This covers every call of a trial: perception's
// learning period, the learning episodes and refinement's evaluation episodes. CreateWorld
// and CloseWorld are ordinary calls from inside the fiber.
//
// Because each trial only ever sees its own world's observations, in its own order, a trial's
// result is the same whatever K, the executor, or the other trials it shares ticks with.
//
// A lost server (a tick item or a trial's own call failing with LostServer, trial.h) fails
// the whole tick: every trial in flight on the connection ends there, is logged and waits
// for ServerFailover::Reconnect; once a server answers, they run again from their specs on
// the new client, before any new trial. When no server answers (or the failover does not
// wait), each of them finishes with the loss and the worker takes no more trials.
//
// Fiber stacks are InterleaveOptions::stack_bytes each, followed by a guard page
// (boost::context::protected_fixedsize_stack), so an overflow faults instead of corrupting
// memory; they are allocated per trial, never per step. Per tick nothing is allocated once the
// tick buffers have reached K items. Not thread-safe: one worker per thread.

#include <cstddef>
#include <memory>

#include "agent/runtime/server_failover.h"
#include "agent/runtime/tick_executor.h"
#include "agent/runtime/trial_worker.h"
#include "pong/client/client.h"

namespace bootstrap::runtime {

struct InterleaveOptions {
  int trials = 16;  // K: trials run at once, >= 1 (1 = lock-step, one trial at a time)
  // The stack of each trial's fiber, bytes. The deepest trial path (perception's learning
  // period writing a unit file) uses well under a tenth of it.
  size_t stack_bytes = size_t{512} * 1024;
  // Send each tick as Batch requests when the server takes them (BatchExecutor); false, or a
  // server without the "batch" capability: item by item (ItemByItemExecutor).
  bool batches = true;
};

class InterleavedTrialWorker final : public TrialWorker {
 public:
  // Runs its trials on servers.client() (owned): worlds are created and closed on it, ticks go
  // through MakeTickExecutor(client, options.batches); after a loss, on the client that
  // servers.Reconnect() gives. CHECKs options.trials >= 1.
  InterleavedTrialWorker(ServerFailover servers, InterleaveOptions options);
  ~InterleavedTrialWorker() override;

  void Run(const NextTrial& next, const EpisodeCallback& on_episode, const ServerLog& log) override;
  int reruns() const override { return reruns_; }

 private:
  struct Slot;
  ServerFailover servers_;
  InterleaveOptions options_;
  std::unique_ptr<TickExecutor> executor_;
  int reruns_ = 0;
};

}  // namespace bootstrap::runtime
