#pragma once

// The experiments' figures as PNG, drawn by gnuplot (Debian's gnuplot-nox, pngcairo terminal)
// from a summary.json (summary.h). Each figure's data file and complete gnuplot script are
// kept in <out>/plots/ so it can be redrawn or restyled with `cd <out>/plots && gnuplot X.gp`.
//   fig5       -> fig5.png: mean hits per episode with 95% bands (paper Fig. 5)
//   fig6-loi   -> fig6_loi.png: per-variable bars of mean hits over all episodes (Fig. 6
//                 left), and fig6_loi_curves.png: the per-episode curves
//   fig6-tiles -> fig6_tiles.png: the three curves over the first episodes (Fig. 6 right)
//   refinement-readings, robustness -> <experiment>.png: one bar per agent of mean hits over
//                 all episodes, and <experiment>_curves.png: the per-episode curves

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pong/common/status.h"

namespace bootstrap::analysis {

// Draws the figures of `summary` into `out_dir`, running `gnuplot` (a program name looked up
// on PATH, or a path). Returns the PNG paths; kUnavailable when gnuplot cannot be run or
// fails (its exit status in the message), kInvalidArgument for a summary without agents.
p2p::Result<std::vector<std::filesystem::path>> WritePlots(const nlohmann::json& summary,
                                                           const std::filesystem::path& out_dir,
                                                           const std::string& gnuplot = "gnuplot");

}  // namespace bootstrap::analysis
