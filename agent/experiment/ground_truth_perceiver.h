#pragma once

// GroundTruthPerceiver: THE ONE PLACE WHERE GROUND TRUTH FEEDS AN AGENT. Experiment iteration's
// upper reference (the `truth` arm, runtime::AgentKind::kTruth) learns over the true surface
// variables the server reports (GetGroundTruth; pong-server --ground-truth, or the embedded
// server of `bootstrap-agent experiment iteration`), never over what it sees: it marks how
// well representation iteration could do with perfect perception and an immediate notice.
// No other agent reads ground truth (tests/isolation/check_agent_isolation.sh allows this
// file alone).
//
// Its surface variables are named as perception names them: y_l and y_r (the paddles'
// centre rows), x_p and y_p (the puck's centre), and x_p2, y_p2 once a second puck is in
// the world; each centre is that of the object's rendered pixels (its rectangle rounded to
// the pixel), the value clean perception gives. Its notice: the true set of objects it
// names differs from the one it was built for (a second puck came in). Not thread-safe.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/runtime/trial.h"
#include "agent/runtime/watching_perceiver.h"
#include "pong/client/client.h"
#include "pong/common/status.h"

namespace bootstrap::experiment {

class GroundTruthPerceiver final : public runtime::WatchingPerceiver {
 public:
  // Reads the world `world()` of `client` once to name its variables (both borrowed).
  // kFailedPrecondition when the server does not serve ground truth (start pong-server with
  // --ground-truth).
  static p2p::Result<std::unique_ptr<runtime::WatchingPerceiver>> Create(
      pong::client::Client& client, std::function<uint64_t()> world);

  void BeginEpisode() override;
  // Ignores the frame: asks the server for the world's true objects.
  void Observe(p2p::BitFrameView frame) override;
  const std::vector<std::string>& surface_variable_names() const override { return names_; }
  std::span<const double> surface_values() const override { return values_; }
  const std::optional<perception::ChangeNotice>& notice() const override { return notice_; }
  int64_t frames() const override { return frames_; }
  std::string Describe() const override;

 private:
  GroundTruthPerceiver(pong::client::Client& client, std::function<uint64_t()> world,
                       std::vector<std::string> objects);

  pong::client::Client& client_;
  std::function<uint64_t()> world_;
  std::vector<std::string> objects_;  // the true objects it names, in variable order
  std::vector<std::string> names_;
  std::vector<double> values_;
  std::optional<perception::ChangeNotice> notice_;
  int64_t frames_ = 0;
  int episode_frame_ = -1;
};

// The truth arm's runtime::TrialSpec::reference_perception: a GroundTruthPerceiver of the
// trial's current world in every round.
decltype(runtime::TrialSpec::reference_perception) TruthArmPerception();

}  // namespace bootstrap::experiment
