#include "agent/learning/tile_coding_agent.h"

#include <cmath>
#include <utility>

namespace bootstrap::learning {
namespace {

SarsaConfig TiledSarsa(const TileCodingAgentConfig& config) {
  SarsaConfig sarsa = config.sarsa;
  sarsa.alpha /= config.num_tilings;
  return sarsa;
}

TileCoderConfig CoderConfig(const TileCodingAgentConfig& config, size_t num_inputs) {
  TileCoderConfig coder;
  coder.num_tilings = config.num_tilings;
  coder.tile_widths.assign(num_inputs, config.tile_width);
  coder.memory_size = config.memory_size;
  return coder;
}

}  // namespace

p2p::Result<std::unique_ptr<TileCodingAgent>> TileCodingAgent::Create(
    std::vector<std::string> surface_names, const std::vector<Variable>& inputs, uint64_t seed,
    const TileCodingAgentConfig& config) {
  if (auto s = config.sarsa.Validate(); !s.ok()) return s;
  if (auto s = CoderConfig(config, inputs.size()).Validate(); !s.ok()) return s;
  const DerivedVariables derived(surface_names);
  std::vector<Source> sources;
  std::vector<std::string> names;
  for (const Variable& input : inputs) {
    Source source;
    bool found = false;
    if (!input.derived()) {
      for (size_t i = 0; i < surface_names.size() && !found; ++i) {
        if (surface_names[i] == input.first) {
          source = {false, static_cast<int>(i)};
          found = true;
        }
      }
    } else if (const auto d = derived.Find(input)) {
      source = {true, *d};
      found = true;
    }
    if (!found) {
      std::string known;
      for (const auto& n : surface_names) known += (known.empty() ? "" : ", ") + n;
      for (const auto& n : derived.names()) known += ", " + n;
      return p2p::NotFound("tile coding input '" + input.Name() +
                           "' is neither a surface nor a derived variable (known: " + known + ")");
    }
    sources.push_back(source);
    names.push_back(input.Name());
  }
  return std::unique_ptr<TileCodingAgent>(new TileCodingAgent(
      std::move(surface_names), std::move(names), std::move(sources), seed, config));
}

TileCodingAgent::TileCodingAgent(std::vector<std::string> surface_names,
                                 std::vector<std::string> inputs, std::vector<Source> sources,
                                 uint64_t seed, const TileCodingAgentConfig& config)
    : LinearSarsaAgent(std::move(surface_names), config.memory_size, config.num_tilings,
                       TiledSarsa(config), seed),
      inputs_(std::move(inputs)),
      sources_(std::move(sources)),
      coder_(CoderConfig(config, inputs_.size())),
      input_values_(inputs_.size()) {}

void TileCodingAgent::ComputeFeatures(std::span<const double> surface, ActiveFeatures& active) {
  bool all_finite = true;
  for (size_t k = 0; k < sources_.size(); ++k) {
    const Source& s = sources_[k];
    input_values_[k] = s.derived ? derived().values()[static_cast<size_t>(s.index)]
                                 : surface[static_cast<size_t>(s.index)];
    all_finite = all_finite && std::isfinite(input_values_[k]);
  }
  if (all_finite) {
    coder_.Tiles(input_values_, active);
  } else {
    active.Clear();
  }
}

}  // namespace bootstrap::learning
