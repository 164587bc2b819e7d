#include "agent/experiment/landmark_report.h"

#include <charconv>
#include <map>
#include <set>

namespace bootstrap::experiment {

std::optional<NamedLandmarks> ParseLandmarkName(const std::string& text) {
  const auto open = text.find(" {");
  if (open == std::string::npos) {
    if (text.find_first_of("{}") != std::string::npos) return std::nullopt;
    return NamedLandmarks{text, {0.0}};
  }
  if (text.back() != '}') return std::nullopt;
  NamedLandmarks out{text.substr(0, open), {}};
  const char* p = text.data() + open + 2;
  const char* end = text.data() + text.size() - 1;
  while (p < end) {
    double v = 0;
    const auto [next, ec] = std::from_chars(p, end, v);
    if (ec != std::errc()) return std::nullopt;
    out.landmarks.push_back(v);
    p = next;
    if (p < end && *p == ' ') ++p;
  }
  if (out.landmarks.empty()) return std::nullopt;
  return out;
}

nlohmann::json LandmarkReport(const ExperimentConfig& config,
                              const std::vector<analysis::TrialRow>& rows) {
  nlohmann::json report = nlohmann::json::object();
  for (const Arm& arm : config.arms) {
    if (arm.kind != runtime::AgentKind::kLandmarks) continue;
    // Each trial's last episode (rows may come in any order).
    std::map<int, const analysis::TrialRow*> last;
    for (const analysis::TrialRow& row : rows) {
      if (row.agent != arm.name) continue;
      auto& slot = last[row.trial];
      if (slot == nullptr || row.record.episode > slot->record.episode) slot = &row;
    }
    nlohmann::json trials = nlohmann::json::array();
    std::map<std::string, std::map<double, int>> learned;  // variable -> value -> trials
    std::map<std::string, int> trials_learning;
    for (const auto& [trial, row] : last) {
      nlohmann::json landmarks = nlohmann::json::object();
      for (const std::string& text : row->record.variables) {
        const auto named = ParseLandmarkName(text);
        if (!named || named->landmarks == std::vector<double>{0.0}) continue;
        landmarks[named->variable] = named->landmarks;
        ++trials_learning[named->variable];
        for (double v : std::set<double>(named->landmarks.begin(), named->landmarks.end())) {
          if (v != 0) ++learned[named->variable][v];
        }
      }
      trials.push_back({{"trial", trial}, {"landmarks", std::move(landmarks)}});
    }
    nlohmann::json variables = nlohmann::json::object();
    for (const auto& [variable, values] : learned) {
      nlohmann::json list = nlohmann::json::array();
      for (const auto& [value, count] : values)
        list.push_back({{"value", value}, {"trials", count}});
      variables[variable] = {{"trials", trials_learning[variable]}, {"learned", std::move(list)}};
    }
    report[arm.name] = {{"trials", std::move(trials)}, {"variables", std::move(variables)}};
  }
  return report;
}

}  // namespace bootstrap::experiment
