#pragma once

// TrialTelemetry: a trial's world and perceiver seen by its telemetry. The runtime gives the
// trial's episodes these two stand-ins instead of its world and perceiver when telemetry is
// on; they forward every call unchanged (the trial's results do not depend on them) and, after
// the perceiver has taken in each frame, publish what it holds (pong.telemetry.v1.Perceived):
// every object's tracker box and centroid, the surface values, the action, the reward; when
// someone subscribed to the trial's world, and nothing is built otherwise.
//
// Borrows everything (all must outlive it). Not thread-safe (one trial's).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/core/perceiver.h"
#include "agent/core/pixel_world.h"
#include "agent/telemetry/telemetry_publisher.h"
#include "pong/client/observation.h"
#include "pong/telemetry/v1/telemetry.pb.h"

namespace bootstrap::telemetry {

class TrialTelemetry {
 public:
  // `world` is the trial's world and `observation` its latest observation (the server's
  // episode and step numbers), `perceiver` what the learning period returned (its objects
  // are reported when it is a perception::LearnedPerceiver). `agent` and `agent_seed` label
  // the messages.
  TrialTelemetry(TelemetryPublisher& publisher, PixelWorld& world,
                 const pong::client::Observation& observation, uint64_t world_id,
                 Perceiver& perceiver, std::string agent, uint64_t agent_seed);
  TrialTelemetry(const TrialTelemetry&) = delete;
  TrialTelemetry& operator=(const TrialTelemetry&) = delete;

  PixelWorld& world() { return world_; }
  Perceiver& perceiver() { return perceiver_; }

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
    void BeginEpisode() override { owner_.inner_perceiver_.BeginEpisode(); }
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

  void PublishPerceived();

  TelemetryPublisher& publisher_;
  const pong::client::Observation& observation_;
  Perceiver& inner_perceiver_;
  World world_;
  Observer perceiver_;
  const std::string topic_;
  pong::telemetry::v1::Telemetry message_;  // reused: its fields are overwritten per frame
};

}  // namespace bootstrap::telemetry
