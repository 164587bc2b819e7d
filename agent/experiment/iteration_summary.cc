#include "agent/experiment/iteration_summary.h"

#include <algorithm>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "agent/analysis/statistics.h"
#include "agent/experiment/experiment_summary.h"

namespace bootstrap::experiment {
namespace {

constexpr int kBaselineEpisodes = 5;  // the episodes before the change a recovery must reach
constexpr int kRecoveryWindow = 3;    // episodes averaged when testing a recovery

nlohmann::json MeanWithInterval(const std::vector<double>& values) {
  const analysis::SampleStats s = analysis::Describe(values);
  const analysis::Interval ci = analysis::MeanConfidenceInterval(s);
  if (s.n == 0) return {{"n", 0}, {"mean", nullptr}, {"ci95", nullptr}};
  return {{"n", s.n}, {"mean", s.mean}, {"ci95", {ci.low, ci.high}}};
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

nlohmann::json Spread(const std::vector<double>& values, int of) {
  nlohmann::json j = MeanWithInterval(values);
  j["of"] = of;
  j["median"] = values.empty() ? nlohmann::json() : nlohmann::json(Median(values));
  return j;
}

}  // namespace

nlohmann::json IterationRows(const ExperimentConfig& config,
                             const std::vector<analysis::TrialRow>& rows,
                             const nlohmann::json& events) {
  nlohmann::json out = nlohmann::json::array();
  if (config.kind != ExperimentKind::kIteration) return out;
  // Per arm, per trial: the episodes' hits and returns, in episode order.
  std::map<std::string, std::map<int, std::vector<const analysis::TrialRow*>>> by_arm;
  for (const analysis::TrialRow& r : rows) by_arm[r.agent][r.trial].push_back(&r);
  std::map<std::string, std::map<int, std::vector<const nlohmann::json*>>> events_of;
  for (const auto& e : events) {
    events_of[e["agent"].get<std::string>()][e["trial"].get<int>()].push_back(&e);
  }
  for (const Setting& setting : Settings(config)) {
    nlohmann::json row = {{"setting", setting.name}, {"description", setting.description}};
    for (const auto& [role, arm_name] : setting.arms) {
      // (Clang 14 cannot capture a structured binding in a lambda: a named reference can be.)
      const std::string& name = arm_name;
      const auto arm = std::find_if(config.arms.begin(), config.arms.end(),
                                    [&](const Arm& a) { return a.name == name; });
      const int change = arm->change ? static_cast<int>(arm->change->episode()) : 1;
      std::vector<double> before, after, recovery, noticed, bootstraps, kept, added;
      int trials = 0;
      int early_notices = 0;
      for (const auto& [trial, episodes] : by_arm[arm_name]) {
        ++trials;
        std::vector<double> b, a;
        for (const analysis::TrialRow* r : episodes) {
          (r->record.episode < change ? b : a).push_back(r->record.hits);
        }
        if (!b.empty()) before.push_back(analysis::Describe(b).mean);
        if (!a.empty()) after.push_back(analysis::Describe(a).mean);
        // Recovery of the return.
        const std::vector<const analysis::TrialRow*>& of_trial = episodes;
        const auto ret = [&](int episode) { return of_trial[episode - 1]->record.episode_return; };
        const int first_base = std::max(1, change - kBaselineEpisodes);
        if (change > 1 && static_cast<int>(episodes.size()) >= change) {
          double base = 0;
          for (int e = first_base; e < change; ++e) base += ret(e);
          base /= change - first_base;
          for (int e = change; e + kRecoveryWindow - 1 <= static_cast<int>(episodes.size()); ++e) {
            double window = 0;
            for (int w = 0; w < kRecoveryWindow; ++w) window += ret(e + w);
            if (window / kRecoveryWindow >= base) {
              recovery.push_back(e - change);
              break;
            }
          }
        }
        // Events.
        int rebootstraps = 0;
        bool counted_notice = false;
        bool counted_bootstrap = false;
        bool noticed_early = false;
        for (const nlohmann::json* e : events_of[arm_name][trial]) {
          const std::string kind = (*e)["kind"].get<std::string>();
          const int64_t since = (*e)["frames_since_change"].get<int64_t>();
          if (kind == "noticed") {
            if (since < 0) {
              noticed_early = true;
            } else if (!counted_notice) {
              noticed.push_back(static_cast<double>(since));
              counted_notice = true;
            }
          }
          if (kind == "bootstrapped") {
            ++rebootstraps;
            if (counted_notice && !counted_bootstrap) {
              kept.push_back(static_cast<double>((*e)["kept"].size()));
              added.push_back(static_cast<double>((*e)["added"].size()));
              counted_bootstrap = true;
            }
          }
        }
        bootstraps.push_back(rebootstraps);
        if (noticed_early) ++early_notices;
      }
      row[role] = {{"agent", arm_name},
                   {"trials", trials},
                   {"mean_hits_before", MeanWithInterval(before)},
                   {"mean_hits_after", MeanWithInterval(after)},
                   {"episodes_until_recovered", Spread(recovery, trials)},
                   {"frames_until_noticed", Spread(noticed, trials)},
                   {"trials_noticing_before_the_change", early_notices},
                   {"bootstraps_per_trial", MeanWithInterval(bootstraps)},
                   {"variables_kept", MeanWithInterval(kept)},
                   {"variables_added", MeanWithInterval(added)}};
    }
    out.push_back(std::move(row));
  }
  return out;
}

}  // namespace bootstrap::experiment
