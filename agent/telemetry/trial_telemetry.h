#pragma once

// TrialTelemetry: a trial's world and perceiver seen by its telemetry. The runtime gives the
// trial's episodes these two stand-ins instead of its world and perceiver when telemetry or a
// recording is on; they forward every call unchanged (the trial's results do not depend on
// them) and, after the perceiver has taken in each frame, publish what it holds
// (pong.telemetry.v1.Perceived): every object's tracker box and centroid, the surface values,
// the derived variables with their qualitative values and whether the agent uses them, the
// action, the reward. At each episode's first frame, at the first frame after someone
// subscribed and after refinement, it publishes what the trial learned
// (pong.telemetry.v1.Learned): the static background, the objects with their percepts (Table
// I), the variables and refinement's decisions. All of it only when someone subscribed to the
// trial's world (or trial): no message is built otherwise. A FrameSink (perceived_frame.h), when
// given, gets every frame's objects and qualitative state in plain values, subscribers or not.
// The derived variables are computed here, from the surface values, with the agent's
// definitions (learning::DerivedVariables, the agent's tolerance): the agent's own are not
// touched.
//
// Borrows everything (all must outlive it). Not thread-safe (one trial's).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/core/episode_record.h"
#include "agent/core/perceiver.h"
#include "agent/core/pixel_world.h"
#include "agent/learning/agent.h"
#include "agent/learning/derived_variables.h"
#include "agent/learning/refinement.h"
#include "agent/telemetry/perceived_frame.h"
#include "agent/telemetry/telemetry_publisher.h"
#include "pong/client/observation.h"
#include "pong/telemetry/v1/telemetry.pb.h"

namespace bootstrap::telemetry {

class TrialTelemetry {
 public:
  // `world` is the trial's world and `observation` its latest observation (the server's
  // episode and step numbers), `perceiver` what the learning period returned (its objects
  // are reported when it is a perception::LearnedPerceiver). `agent` and `agent_seed` label
  // the messages; `trial` ("trial/<k>/agent/<a>/", or empty) is the trial's second topic.
  // `publisher` and `sink` may each be null (not both, or nothing is seen).
  TrialTelemetry(TelemetryPublisher* publisher, PixelWorld& world,
                 const pong::client::Observation& observation, uint64_t world_id,
                 Perceiver& perceiver, std::string agent, uint64_t agent_seed,
                 std::string trial = {}, FrameSink* sink = nullptr);
  TrialTelemetry(const TrialTelemetry&) = delete;
  TrialTelemetry& operator=(const TrialTelemetry&) = delete;

  PixelWorld& world() { return world_; }
  Perceiver& perceiver() { return perceiver_; }

  // The trial's agent, once built (borrowed): a qualitative agent's derived variables, their
  // tolerance and the ones in use are reported from then on.
  void AttachAgent(const learning::Agent& agent);
  // After each learning episode (runtime::EpisodeCallback's arguments): a refinement's report
  // is kept and published with what was learned.
  void EpisodeEnded(const EpisodeRecord& record, const learning::RefinementReport* refinement);

 private:
  class World final : public PixelWorld {
   public:
    explicit World(PixelWorld& inner) : inner_(inner) {}
    p2p::Status Reset(std::optional<uint64_t> seed) override;
    p2p::Status Step(Action action) override;
    p2p::BitFrameView frame() const override { return inner_.frame(); }
    double reward() const override { return inner_.reward(); }
    bool terminated() const override { return inner_.terminated(); }
    bool truncated() const override { return inner_.truncated(); }
    std::optional<Action> last_action() const { return last_action_; }

   private:
    PixelWorld& inner_;
    std::optional<Action> last_action_;  // nullopt after a reset
  };

  class Observer final : public Perceiver {
   public:
    explicit Observer(TrialTelemetry& owner) : owner_(owner) {}
    void BeginEpisode() override;
    void Observe(p2p::BitFrameView frame) override;
    const std::vector<std::string>& surface_variable_names() const override {
      return owner_.inner_perceiver_.surface_variable_names();
    }
    std::span<const double> surface_values() const override {
      return owner_.inner_perceiver_.surface_values();
    }

   private:
    TrialTelemetry& owner_;
  };

  // After each frame: the sink's view and the published one.
  void AfterFrame();
  // Brings derived_ to the current frame (once per frame).
  void UpdateDerived();
  void FeedSink();
  void PublishPerceived(bool world_wanted, bool trial_wanted);
  // Fills message_ with what was learned (the `learned` kind).
  void BuildLearned();
  void FillDerived(pong::telemetry::v1::Perceived& perceived);
  void PublishOnWanted(bool world_wanted, bool trial_wanted);

  TelemetryPublisher* publisher_;
  FrameSink* sink_;
  const pong::client::Observation& observation_;
  Perceiver& inner_perceiver_;
  World world_;
  Observer perceiver_;
  const std::string topic_;
  const std::string trial_topic_;           // empty when the trial has none
  pong::telemetry::v1::Telemetry message_;  // reused: its fields are overwritten per frame
  const learning::Agent* agent_ = nullptr;
  std::optional<learning::DerivedVariables> derived_;  // with a qualitative agent
  double tolerance_ = 0;
  std::optional<learning::RefinementReport> refinement_;
  int refined_after_ = 0;      // the episode that triggered refinement_
  bool learned_due_ = true;    // publish Learned before the next Perceived
  bool derived_stale_ = true;  // derived_ missed frames: start it as at an episode's first
  // The sink's buffers, reused frame to frame.
  bool episode_start_ = false;
  std::vector<std::string> object_names_;
  std::vector<TrackedObject> objects_;
  std::vector<int> in_use_;  // derived variables in use this episode
  std::vector<std::string> in_use_names_;
  std::vector<int8_t> qualitative_;
};

}  // namespace bootstrap::telemetry
