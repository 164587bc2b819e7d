#pragma once

// TrackingEnvironment: a hand-made learning::Environment, a one-dimensional stand-in for Pong
// in surface variables: a puck moving vertically at 1-1.5 px/step and bouncing in [10, 190],
// a paddle moved 2 px/step by the action. Every 50 steps the puck "reaches the paddle": +1 if
// they are within 15 px, else -1 and the episode terminates. Truncated at 1000 steps (at most
// 20 hits). Deterministic given the seed. Its surface variables are one of two layouts:
//   kPaddlePuckConstant  {y_l, y_p, z}: the paddle, the puck and a constant z = 50;
//   kTwoPaddles          {y_l, y_r, y_p}: two paddles at one position (they move together, as
//                        in Pong), then the puck.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/learning/environment.h"
#include "pong/common/rng.h"

namespace bootstrap::testing {

using learning::EpisodeEnd;

class TrackingEnvironment final : public learning::Environment {
 public:
  enum class Layout { kPaddlePuckConstant, kTwoPaddles };

  explicit TrackingEnvironment(uint64_t seed, Layout layout = Layout::kPaddlePuckConstant)
      : layout_(layout), rng_(seed) {
    names_ = layout == Layout::kPaddlePuckConstant ? std::vector<std::string>{"y_l", "y_p", "z"}
                                                   : std::vector<std::string>{"y_l", "y_r", "y_p"};
  }

  const std::vector<std::string>& surface_variable_names() const override { return names_; }
  p2p::Status Reset(std::optional<uint64_t> seed) override {
    if (seed) rng_ = p2p::Rng(*seed);
    reset_seeds.push_back(seed);
    paddle_ = 100;
    puck_ = rng_.Uniform(30, 170);
    vy_ = rng_.Uniform(1.0, 1.5) * (rng_.Bernoulli(0.5) ? 1 : -1);
    steps_ = 0;
    reward_ = 0;
    end_ = EpisodeEnd::kContinuing;
    Publish();
    return p2p::Status::Ok();
  }
  p2p::Status Step(Action action) override {
    if (end_ != EpisodeEnd::kContinuing) return p2p::FailedPrecondition("episode over");
    if (action == Action::kUp) paddle_ = std::max(15.0, paddle_ - 2);
    if (action == Action::kDown) paddle_ = std::min(185.0, paddle_ + 2);
    puck_ += vy_;
    if (puck_ < 10 || puck_ > 190) {
      vy_ = -vy_;
      puck_ = puck_ < 10 ? 20 - puck_ : 380 - puck_;
    }
    ++steps_;
    reward_ = 0;
    if (steps_ % 50 == 0) {
      const bool hit = std::abs(paddle_ - puck_) <= 15;
      reward_ = hit ? 1 : -1;
      if (!hit) end_ = EpisodeEnd::kTerminated;
    }
    if (end_ == EpisodeEnd::kContinuing && steps_ >= 1000) end_ = EpisodeEnd::kTruncated;
    Publish();
    return p2p::Status::Ok();
  }
  std::span<const double> surface_values() const override { return values_; }
  double reward() const override { return reward_; }
  EpisodeEnd end() const override { return end_; }

  std::vector<std::optional<uint64_t>> reset_seeds;  // every Reset's seed, in order

 private:
  void Publish() {
    if (layout_ == Layout::kPaddlePuckConstant) {
      values_ = {paddle_, puck_, 50.0};
    } else {
      values_ = {paddle_, paddle_, puck_};
    }
  }

  Layout layout_;
  std::vector<std::string> names_;
  std::vector<double> values_ = {0, 0, 0};
  p2p::Rng rng_;
  double paddle_ = 100, puck_ = 100, vy_ = 1;
  int steps_ = 0;
  double reward_ = 0;
  EpisodeEnd end_ = EpisodeEnd::kContinuing;
};

}  // namespace bootstrap::testing
