#pragma once

// TileCodingAgent: the tile-coding baseline of paper Fig. 6 right. Sarsa(lambda) (the same
// learner as the qualitative agent, sarsa_lambda.h) over the tiles of a TileCoder
// (tile_coder.h) laid over chosen input variables, each a surface variable or a derived one
// (variable.h): {y_p, y_l} for the surface space (y_paddle = y_l: both paddles move together)
// or {y_l - y_p} for the discovered space. The step size is alpha / num_tilings.
//
// A state where any input is NaN (an object not tracked) has no active tiles: all its action
// values are 0. Allocation-free per step except when the tile table stores a new tile (it
// never allocates; see index_hash_table.h). Not thread-safe.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agent/learning/linear_sarsa_agent.h"
#include "agent/learning/tile_coder.h"
#include "agent/learning/variable.h"
#include "pong/common/status.h"

namespace bootstrap::learning {

struct TileCodingAgentConfig {
  SarsaConfig sarsa;       // its alpha is divided by num_tilings
  int num_tilings = 8;     // tilings, >= 1
  double tile_width = 20;  // pixels, every input: 10 tiles across a 200 px field, > 0
  int memory_size = 4096;  // tile table size (ample: (y_p, y_l) visits under 8 * 11 * 11)
};

class TileCodingAgent final : public LinearSarsaAgent {
 public:
  // `inputs` are surface variables of `surface_names` or derived variables of them.
  // kNotFound when one is neither, kInvalidArgument for a bad config.
  static p2p::Result<std::unique_ptr<TileCodingAgent>> Create(
      std::vector<std::string> surface_names, const std::vector<Variable>& inputs, uint64_t seed,
      const TileCodingAgentConfig& config = {});

  // The input names.
  std::vector<std::string> VariablesInUse() const override { return inputs_; }

  const TileCoder& coder() const { return coder_; }

 private:
  // Where an input's value comes from.
  struct Source {
    bool derived = false;
    int index = 0;
  };
  TileCodingAgent(std::vector<std::string> surface_names, std::vector<std::string> inputs,
                  std::vector<Source> sources, uint64_t seed, const TileCodingAgentConfig& config);
  void ComputeFeatures(std::span<const double> surface, ActiveFeatures& active) override;

  std::vector<std::string> inputs_;
  std::vector<Source> sources_;
  TileCoder coder_;
  std::vector<double> input_values_;
};

}  // namespace bootstrap::learning
