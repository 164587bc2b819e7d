#pragma once

// The experiments' figures as PNG, drawn by gnuplot (Debian's gnuplot-nox, pngcairo terminal)
// from a summary.json (summary.h). Each figure's data file and complete gnuplot script are
// kept in <out>/plots/ so it can be redrawn or restyled with `cd <out>/plots && gnuplot X.gp`.
//   fig5       -> fig5.png: mean hits per episode with 95% bands (paper Fig. 5)
//   fig6-loi   -> fig6_loi.png: per-variable bars of mean hits over all episodes (Fig. 6
//                 left), and fig6_loi_curves.png: the per-episode curves
//   fig6-tiles -> fig6_tiles.png: the three curves over the first episodes (Fig. 6 right)
//   refinement-readings, robustness, landmarks -> <experiment>.png: one bar per agent of
//                 mean hits over all episodes, and <experiment>_curves.png: the per-episode
//                 curves
// A 95% band or error bar is drawn clipped to the hits an episode can hold: at least 0 and
// at most MostHitsPerEpisode of the summary's world (robustness's arms play worlds of their
// own, so there only at 0); the y axis label says so. summary.json keeps the intervals as
// computed.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pong/common/status.h"

namespace bootstrap::analysis {

// The most hits an episode of `world_config` (a summary.json's, with every field) can hold,
// an upper bound: |vx| is puck_speed_x for the whole episode, so by its step cap the puck has
// travelled max_steps * puck_speed_x px along x, the first hit after the distance from its
// start to the nearer paddle face and each further one after the distance between the faces
// (docs/world.md, "One step"; 11 at the defaults). nullopt when a field is missing or the
// geometry leaves no room between the paddles.
std::optional<int> MostHitsPerEpisode(const nlohmann::json& world_config);

// Draws the figures of `summary` into `out_dir`, running `gnuplot` (a program name looked up
// on PATH, or a path). Returns the PNG paths; kUnavailable when gnuplot cannot be run or
// fails (its exit status in the message), kInvalidArgument for a summary without agents.
p2p::Result<std::vector<std::filesystem::path>> WritePlots(const nlohmann::json& summary,
                                                           const std::filesystem::path& out_dir,
                                                           const std::string& gnuplot = "gnuplot");

}  // namespace bootstrap::analysis
