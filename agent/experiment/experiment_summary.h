#pragma once

// What summary.json (agent/analysis/summary.h) says of an experiment: the paper's claims for
// its figure, and the description of the run the analysis records with the statistics.

#include <vector>

#include "agent/analysis/summary.h"
#include "agent/experiment/experiment_config.h"

namespace bootstrap::experiment {

// The paper's claims for this experiment, restricted to agents the config has.
//   fig5: full > random, loi > random, loo > random, loi > full, loo > full, loi > loo,
//        each over the last 10 episodes (21-30) and then, when there are more than 10, each
//        over all episodes.
//   fig6-loi (all episodes): "y_r - y_p" and "y_l - y_p" each > every other variable.
//   fig6-tiles (all episodes): qual-derived > tile-derived > tile-surface, and
//        qual-derived > tile-surface.
std::vector<analysis::Comparison> PaperComparisons(const ExperimentConfig& config);

// The summary's description of `config`: its manifest's experiment, counts, seeds, world and
// agents (ManifestJson), the shard when it is one of several, and PaperComparisons(config).
analysis::SummarySpec MakeSummarySpec(const ExperimentConfig& config);

}  // namespace bootstrap::experiment
