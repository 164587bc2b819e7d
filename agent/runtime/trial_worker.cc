#include "agent/runtime/trial_worker.h"

#include <utility>

namespace bootstrap::runtime {
namespace {

class SequentialWorker final : public TrialWorker {
 public:
  explicit SequentialWorker(TrialFunction trial) : trial_(std::move(trial)) {}

  void Run(const NextTrial& next, const EpisodeCallback& on_episode, const ServerLog&) override {
    while (std::optional<TrialTask> task = next()) task->finish(trial_(task->spec, on_episode));
  }
  int reruns() const override { return 0; }

 private:
  TrialFunction trial_;
};

}  // namespace

std::unique_ptr<TrialWorker> MakeSequentialWorker(TrialFunction trial) {
  return std::make_unique<SequentialWorker>(std::move(trial));
}

}  // namespace bootstrap::runtime
