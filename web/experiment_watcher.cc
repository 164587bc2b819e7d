#include "web/experiment_watcher.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string_view>
#include <system_error>

namespace pong::web {

namespace fs = std::filesystem;

namespace {

std::optional<std::string> ReadWhole(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return text.str();
}

double ModifiedAt(const fs::path& path) {
  std::error_code error;
  const auto time = fs::last_write_time(path, error);
  if (error) return 0;
  const auto since_epoch = std::chrono::file_clock::to_sys(time);
  return std::chrono::duration<double>(since_epoch.time_since_epoch()).count();
}

// The integer at the front of `text`, which then starts after the comma that follows it.
std::optional<int64_t> TakeInteger(std::string_view& text) {
  int64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end == text.data() + text.size() || *end != ',') return std::nullopt;
  text.remove_prefix(static_cast<size_t>(end - text.data()) + 1);
  return value;
}

// The 95% interval of the mean of `values`, as agent/analysis/statistics.cc computes it for
// summary.json (the same sums in the same order, Boost.Math's t quantile).
CurvePoint Describe(int episode, const std::vector<double>& values) {
  CurvePoint point{.episode = episode, .trials = static_cast<int>(values.size())};
  const int n = point.trials;
  double sum = 0;
  for (double v : values) sum += v;
  point.mean_hits = sum / n;
  point.ci95_low = point.ci95_high = point.mean_hits;
  if (n < 2) return point;
  double squares = 0;
  for (double v : values) squares += (v - point.mean_hits) * (v - point.mean_hits);
  const double variance = squares / (n - 1);
  const double t = boost::math::quantile(boost::math::students_t(n - 1), 0.975);
  const double half = t * std::sqrt(variance / n);
  point.ci95_low = point.mean_hits - half;
  point.ci95_high = point.mean_hits + half;
  return point;
}

}  // namespace

ExperimentWatcher::ExperimentWatcher(fs::path dir) : dir_(std::move(dir)) {}

void ExperimentWatcher::Refresh() {
  error_.clear();
  if (!has_manifest()) ReadManifest();
  if (has_manifest()) ReadUnits();
}

void ExperimentWatcher::ReadManifest() {
  const fs::path path = dir_ / "experiment.json";
  std::error_code exists_error;
  if (!fs::exists(path, exists_error)) return;  // not started yet
  const auto text = ReadWhole(path);
  if (!text) {
    error_ = fmt::format("cannot read {}", path.string());
    return;
  }
  const auto manifest = nlohmann::json::parse(*text, nullptr, false);
  if (manifest.is_discarded() || !manifest.is_object() || !manifest.contains("agents") ||
      !manifest["agents"].is_array() || !manifest.value("trials", nlohmann::json()).is_number() ||
      !manifest.value("episodes", nlohmann::json()).is_number()) {
    error_ = fmt::format(
        "{} is not an experiment's manifest (experiment.json with agents, trials and episodes)",
        path.string());
    return;
  }
  std::vector<std::string> arms;
  for (const auto& agent : manifest["agents"]) {
    if (!agent.is_object() || !agent.value("name", nlohmann::json()).is_string()) {
      error_ = fmt::format("{}: an agent without a name", path.string());
      return;
    }
    arms.push_back(agent["name"].get<std::string>());
  }
  int shard = 0;
  int shards = 1;
  const std::string shard_text =
      manifest.contains("shard") && manifest["shard"].is_string() ? manifest["shard"] : "0/1";
  if (std::sscanf(shard_text.c_str(), "%d/%d", &shard, &shards) != 2 || shards < 1 || shard < 0 ||
      shard >= shards) {
    error_ = fmt::format("{}: shard \"{}\" is not i/n", path.string(), shard_text);
    return;
  }
  const int trials = manifest["trials"].get<int>();
  trials_in_shard_ = trials > shard ? (trials - shard + shards - 1) / shards : 0;
  if (manifest.contains("experiment") && manifest["experiment"].is_string()) {
    experiment_ = manifest["experiment"];
  }
  episodes_ = manifest["episodes"].get<int>();
  units_total_ = trials_in_shard_ * static_cast<int>(arms.size());
  arms_ = std::move(arms);
}

void ExperimentWatcher::ReadUnits() {
  static const std::regex kUnitName(R"(trial-(\d{6})-agent-(\d{2})\.csv)");
  std::error_code error;
  fs::directory_iterator it(dir_ / "units", error);
  if (error) return;  // no unit yet
  for (const auto& entry : it) {
    const std::string name = entry.path().filename().string();
    std::smatch match;
    if (!std::regex_match(name, match, kUnitName)) continue;  // a temporary file
    const std::pair<int, int> key{std::stoi(match[1]), std::stoi(match[2])};
    if (units_.contains(key)) continue;
    if (key.second >= static_cast<int>(arms_.size())) {
      error_ = fmt::format("{}: the manifest has {} agents", entry.path().string(), arms_.size());
      continue;
    }
    const auto text = ReadWhole(entry.path());
    const size_t header_end = text ? text->find('\n') : std::string::npos;
    if (header_end == std::string::npos) {
      error_ = fmt::format("cannot read {}", entry.path().string());
      continue;
    }
    Unit unit;
    unit.rows = text->substr(header_end + 1);
    unit.finished_at = ModifiedAt(entry.path());
    const std::string quoted_arm = "\"" + arms_[static_cast<size_t>(key.second)] + "\",";
    std::string_view rows = unit.rows;
    bool good = rows.empty() || rows.back() == '\n';
    while (good && !rows.empty()) {
      std::string_view line = rows.substr(0, rows.find('\n'));
      rows.remove_prefix(line.size() + 1);
      good = line.starts_with(quoted_arm);
      if (!good) break;
      line.remove_prefix(quoted_arm.size());
      const auto trial = TakeInteger(line);
      const auto episode = TakeInteger(line);
      const auto hits = TakeInteger(line);
      good = trial && episode && hits && *trial == key.first;
      if (good) unit.hits.emplace_back(static_cast<int>(*episode), static_cast<double>(*hits));
    }
    if (!good) {
      error_ = fmt::format("{} is not a unit of agent '{}' in trial {}", entry.path().string(),
                           arms_[static_cast<size_t>(key.second)], key.first);
      continue;
    }
    if (header_.empty()) header_ = text->substr(0, header_end + 1);
    rows_ += static_cast<int>(unit.hits.size());
    units_.emplace(key, std::move(unit));
  }
}

int ExperimentWatcher::trials_done() const {
  int done = 0;
  int trial = -1;
  int arms_of_trial = 0;
  for (const auto& [key, unit] : units_) {
    if (key.first != trial) {
      trial = key.first;
      arms_of_trial = 0;
    }
    if (++arms_of_trial == static_cast<int>(arms_.size())) ++done;
  }
  return done;
}

std::optional<double> ExperimentWatcher::eta_seconds() const {
  const int done = units_done();
  if (units_total_ > 0 && done >= units_total_) return 0.0;
  if (done < 2) return std::nullopt;
  double first = units_.begin()->second.finished_at;
  double last = first;
  for (const auto& [key, unit] : units_) {
    first = std::min(first, unit.finished_at);
    last = std::max(last, unit.finished_at);
  }
  if (last <= first) return std::nullopt;
  const double seconds_per_unit = (last - first) / (done - 1);
  const double now =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  // Time already spent on the next unit counts against the estimate, never below zero.
  return std::max(0.0, seconds_per_unit * (units_total_ - done) - std::max(0.0, now - last));
}

std::vector<CurvePoint> ExperimentWatcher::Curve(int arm) const {
  std::map<int, std::vector<double>> by_episode;  // values in trial order: units_ is sorted
  for (const auto& [key, unit] : units_) {
    if (key.second != arm) continue;
    for (const auto& [episode, hits] : unit.hits) by_episode[episode].push_back(hits);
  }
  std::vector<CurvePoint> curve;
  curve.reserve(by_episode.size());
  for (const auto& [episode, values] : by_episode) curve.push_back(Describe(episode, values));
  return curve;
}

std::string ExperimentWatcher::RowsCsv() const {
  std::string csv = header_;
  for (const auto& [key, unit] : units_) csv += unit.rows;
  return csv;
}

std::string ExperimentWatcher::CurvesCsv() const {
  std::string csv = "agent,episode,trials,mean_hits,ci95_low,ci95_high\n";
  for (size_t a = 0; a < arms_.size(); ++a) {
    for (const auto& p : Curve(static_cast<int>(a))) {
      csv += fmt::format("\"{}\",{},{},{},{},{}\n", arms_[a], p.episode, p.trials, p.mean_hits,
                         p.ci95_low, p.ci95_high);
    }
  }
  return csv;
}

std::string ExperimentWatcher::Json() const {
  nlohmann::json curves = nlohmann::json::array();
  for (size_t a = 0; a < arms_.size(); ++a) {
    nlohmann::json curve = nlohmann::json::array();
    for (const auto& p : Curve(static_cast<int>(a))) {
      curve.push_back({{"episode", p.episode},
                       {"trials", p.trials},
                       {"mean", p.mean_hits},
                       {"low", p.ci95_low},
                       {"high", p.ci95_high}});
    }
    curves.push_back(std::move(curve));
  }
  const auto eta = eta_seconds();
  return nlohmann::json{{"dir", dir_.string()},
                        {"experiment", experiment_},
                        {"error", error_},
                        {"arms", arms_},
                        {"episodes", episodes_},
                        {"trials_planned", trials_in_shard_},
                        {"trials_done", trials_done()},
                        {"units_done", units_done()},
                        {"units_total", units_total_},
                        {"rows", rows_},
                        {"finished", has_manifest() && units_done() >= units_total_},
                        {"eta_seconds", eta ? nlohmann::json(*eta) : nlohmann::json()},
                        {"curves", curves}}
      .dump();
}

}  // namespace pong::web
