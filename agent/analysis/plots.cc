#include "agent/analysis/plots.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>  // environ

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "agent/analysis/atomic_file.h"
#include "agent/analysis/plot_scripts.h"

namespace bootstrap::analysis {
namespace {

namespace fs = std::filesystem;

// A gnuplot double-quoted string literal.
std::string GnuplotString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + '"';
}

p2p::Status RunGnuplot(const std::string& gnuplot, const fs::path& dir, const std::string& script) {
  // gnuplot resolves the data file relative to its working directory: run it in `dir`.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  std::string arg0 = gnuplot;
  std::string arg1 = script;
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, gnuplot.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    return p2p::Unavailable(
        fmt::format("cannot run {}: {} (install gnuplot-nox)", gnuplot, std::strerror(rc)));
  }
  int wstatus = 0;
  while (waitpid(pid, &wstatus, 0) < 0) {
    if (errno != EINTR) return p2p::Unavailable("waitpid on gnuplot failed");
  }
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) {
    return p2p::Unavailable(
        fmt::format("{} {} failed (status {}) in {}", gnuplot, script, wstatus, dir.string()));
  }
  return p2p::Status::Ok();
}

// What a drawn interval may span: no fewer than 0 hits, and no more than `most` when known.
struct HitRange {
  std::optional<int> most;

  double Clip(double hits) const {
    const double top = most ? static_cast<double>(*most) : hits;
    return std::clamp(hits, 0.0, std::max(0.0, top));
  }
  // The y axis label, saying that the intervals are drawn clipped.
  std::string AxisLabel() const {
    return most ? fmt::format("Mean hits per episode (95% CI, clipped to 0-{})", *most)
                : std::string("Mean hits per episode (95% CI, clipped at 0)");
  }
};

std::string CurvesData(const nlohmann::json& summary, const std::vector<std::string>& names,
                       const HitRange& range) {
  std::string data =
      "# episode mean ci95_low ci95_high (the interval clipped to what an "
      "episode can hold)\n";
  for (const auto& name : names) {
    const auto& agent = summary["agents"][name];
    data += fmt::format("# {}\n", name);
    const auto& mean = agent["mean_hits"];
    for (size_t e = 0; e < mean.size(); ++e) {
      data += fmt::format("{} {} {} {}\n", e + 1, mean[e].get<double>(),
                          range.Clip(agent["ci95_low"][e].get<double>()),
                          range.Clip(agent["ci95_high"][e].get<double>()));
    }
    data += "\n\n";
  }
  return data;
}

std::string CurvesHeader(const std::string& stem, const std::vector<std::string>& names,
                         const std::string& title, const HitRange& range) {
  std::string names_list;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) names_list += ',';
    names_list += GnuplotString(names[i]);
  }
  return fmt::format(
      "datafile = {}\noutfile = {}\nn = {}\narray names[{}] = [{}]\ntitle_text = {}\n"
      "ylabel_text = {}\nmost_hits = {}\n\n",
      GnuplotString(fmt::format("{}.dat", stem)), GnuplotString(fmt::format("../{}.png", stem)),
      names.size(), names.size(), names_list, GnuplotString(title),
      GnuplotString(range.AxisLabel()), range.most.value_or(-1));
}

std::string BarsData(const nlohmann::json& summary, const std::vector<std::string>& names,
                     const HitRange& range) {
  std::string data =
      "# position name mean ci95_low ci95_high (the interval clipped to what an episode can "
      "hold)\n";
  for (size_t i = 0; i < names.size(); ++i) {
    const auto& agent = summary["agents"][names[i]];
    data += fmt::format("{} {} {} {} {}\n", i + 1, GnuplotString(names[i]),
                        agent["mean_hits_all_episodes"].get<double>(),
                        range.Clip(agent["ci95_all_episodes"][0].get<double>()),
                        range.Clip(agent["ci95_all_episodes"][1].get<double>()));
  }
  return data;
}

std::string BarsHeader(const std::string& stem, const std::string& title, const HitRange& range) {
  return fmt::format("datafile = {}\noutfile = {}\ntitle_text = {}\nylabel_text = {}\n\n",
                     GnuplotString(fmt::format("{}.dat", stem)),
                     GnuplotString(fmt::format("../{}.png", stem)), GnuplotString(title),
                     GnuplotString(range.AxisLabel()));
}

}  // namespace

std::optional<int> MostHitsPerEpisode(const nlohmann::json& world_config) {
  for (const char* field :
       {"width", "paddle_margin", "paddle_width", "puck_size", "puck_speed_x", "max_steps"}) {
    if (!world_config.contains(field) || !world_config[field].is_number()) return std::nullopt;
  }
  const double width = world_config["width"].get<double>();
  const double face_left =
      world_config["paddle_margin"].get<double>() + world_config["paddle_width"].get<double>();
  const double face_right = width - face_left;
  const double puck = world_config["puck_size"].get<double>();
  const double speed = std::abs(world_config["puck_speed_x"].get<double>());
  const double travel = world_config["max_steps"].get<double>() * speed;
  const double between = face_right - face_left - puck;  // a crossing from face to face
  if (between <= 0 || speed <= 0) return std::nullopt;
  // The puck starts at x = (width - puck_size) / 2; one pixel less to the nearer face keeps
  // the bound above what the rounding of the start can allow.
  const double start = std::floor((width - puck) / 2);
  const double first = std::max(0.0, std::min(start - face_left, face_right - start - puck) - 1);
  if (travel < first) return 0;
  return static_cast<int>(std::floor((travel - first) / between)) + 1;
}

p2p::Result<std::vector<fs::path>> WritePlots(const nlohmann::json& summary,
                                              const fs::path& out_dir, const std::string& gnuplot) {
  std::vector<std::string> names;
  for (const auto& name : summary.value("agent_order", nlohmann::json::array())) {
    names.push_back(name.get<std::string>());
  }
  if (names.empty()) return p2p::InvalidArgument("the summary has no agents to plot");
  const std::string experiment = summary.value("experiment", "");
  const std::string counts =
      fmt::format("{} trials x {} episodes, seed {}", summary.value("trials_included", 0),
                  summary.value("episodes", 0), summary.value("seed", 0ULL));

  // robustness's arms play world variants of their own (a smaller field holds more hits), and
  // iteration's changed worlds (two pucks hit more often), so there the summary's world is no
  // bound.
  const HitRange range{experiment == "robustness" || experiment == "iteration"
                           ? std::nullopt
                           : MostHitsPerEpisode(summary.value("world_config", nlohmann::json()))};

  struct Figure {
    std::string stem;
    std::string data;
    std::string script;
  };
  std::vector<Figure> figures;
  const auto curves = [&](const std::string& stem, const std::string& title) {
    figures.push_back({stem, CurvesData(summary, names, range),
                       CurvesHeader(stem, names, title, range) + std::string(kCurvesTemplate)});
  };
  if (experiment == "fig5") {
    curves("fig5", "Fig. 5: random, full, leave-one-in, leave-one-out (" + counts + ")");
  } else if (experiment == "fig6-loi") {
    figures.push_back(
        {"fig6_loi", BarsData(summary, names, range),
         BarsHeader("fig6_loi", "Fig. 6 left: each qualitative variable alone (" + counts + ")",
                    range) +
             std::string(kBarsTemplate)});
    curves("fig6_loi_curves", "Each qualitative variable alone, per episode (" + counts + ")");
  } else if (experiment == "fig6-tiles") {
    curves("fig6_tiles", "Fig. 6 right: qualitative vs tile coding (" + counts + ")");
  } else if (experiment == "refinement-readings" || experiment == "robustness" ||
             experiment == "landmarks") {
    const std::string title = experiment == "robustness"
                                  ? "Full and leave-one-in over world variants"
                              : experiment == "landmarks"
                                  ? "Fixed (0) and learned landmarks, default world and centre band"
                                  : "Full, leave-one-in and leave-one-out under each reading";
    figures.push_back(
        {experiment, BarsData(summary, names, range),
         BarsHeader(experiment, title + " (" + counts + ")", range) + std::string(kBarsTemplate)});
    curves(experiment + "_curves", title + ", per episode (" + counts + ")");
  } else if (experiment == "iteration") {
    // One figure per change of the world (the arms "<role>/<change>"), the change marked: the
    // first episode of its comparisons after the change.
    const auto& comparisons = summary.value("comparisons", nlohmann::json::array());
    const int change = comparisons.empty() ? 0 : comparisons[0]["episodes"][0].get<int>();
    std::vector<std::string> settings;
    for (const std::string& name : names) {
      const std::string setting = name.substr(name.find('/') + 1);
      if (std::find(settings.begin(), settings.end(), setting) == settings.end()) {
        settings.push_back(setting);
      }
    }
    for (const std::string& setting : settings) {
      std::vector<std::string> arms;
      for (const std::string& name : names) {
        if (name.substr(name.find('/') + 1) == setting) arms.push_back(name);
      }
      const std::string stem = "iteration_" + setting;
      const std::string title =
          fmt::format("Representation iteration: the world changes ({}) ({})", setting, counts);
      figures.push_back(
          {stem, CurvesData(summary, arms, range),
           CurvesHeader(stem, arms, title, range) +
               fmt::format("set arrow from first {0} - 0.5, graph 0 to first {0} - 0.5, graph 1 "
                           "nohead dt 3 lw 2 lc \"red\"\nset label \"the world changes\" at "
                           "first {0} - 0.5, graph 0.97 left offset 0.5, 0 textcolor \"red\"\n",
                           change) +
               std::string(kCurvesTemplate)});
    }
  } else {
    return p2p::InvalidArgument(fmt::format("no figure for experiment '{}'", experiment));
  }

  const fs::path plot_dir = out_dir / "plots";
  std::error_code ec;
  fs::create_directories(plot_dir, ec);
  if (ec)
    return p2p::Unavailable(fmt::format("cannot create {}: {}", plot_dir.string(), ec.message()));
  std::vector<fs::path> pngs;
  for (const Figure& f : figures) {
    if (auto s = WriteFileAtomically(plot_dir / (f.stem + ".dat"), f.data); !s.ok()) return s;
    if (auto s = WriteFileAtomically(plot_dir / (f.stem + ".gp"), f.script); !s.ok()) return s;
    if (auto s = RunGnuplot(gnuplot, plot_dir, f.stem + ".gp"); !s.ok()) return s;
    pngs.push_back(out_dir / (f.stem + ".png"));
  }
  return pngs;
}

}  // namespace bootstrap::analysis
