#include "agent/experiment/perception_survey.h"

#include <algorithm>
#include <map>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "agent/analysis/atomic_file.h"
#include "agent/experiment/experiment_summary.h"
#include "agent/experiment/work_queue.h"
#include "agent/perception/learning_period.h"
#include "agent/runtime/client_world.h"
#include "agent/runtime/trial.h"
#include "agent/runtime/world_channel.h"
#include "pong/common/rng.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;

constexpr char kSurveyDir[] = "perception";

struct Task {
  int trial = 0;
  int setting = 0;  // index into Settings(config)
};

fs::path RecordPath(const fs::path& out_dir, const Task& t) {
  return out_dir / kSurveyDir / fmt::format("trial-{:06}-setting-{:02}.json", t.trial, t.setting);
}

std::vector<Task> ShardTasks(const ExperimentConfig& config, size_t settings) {
  std::vector<Task> tasks;
  for (int k = 0; k < config.trials; ++k) {
    if (!config.shard.Owns(k)) continue;
    for (size_t s = 0; s < settings; ++s) tasks.push_back({k, static_cast<int>(s)});
  }
  return tasks;
}

// The arm whose trials the setting's survey repeats: its first arm (every arm of a setting
// perceives the same world with the same seeds).
const Arm& SurveyArm(const ExperimentConfig& config, const Setting& setting) {
  const std::string& name = setting.arms.front().second;
  const auto it = std::find_if(config.arms.begin(), config.arms.end(),
                               [&](const Arm& a) { return a.name == name; });
  P2P_CHECK_MSG(it != config.arms.end(), "Settings lists the config's arms");
  return *it;
}

}  // namespace

nlohmann::json PerceivedTableJson(const perception::LearnedPerceiver& p) {
  nlohmann::json objects = nlohmann::json::array();
  for (const perception::ObjectModel& o : p.objects()) {
    nlohmann::json statics = nlohmann::json::object();
    nlohmann::json dynamics = nlohmann::json::array();
    for (perception::Percept q : perception::kAllPercepts) {
      const std::string name(perception::PerceptName(q));
      if (o.static_percepts.Contains(q)) {
        statics[name] = o.values[static_cast<size_t>(q)];
      } else {
        dynamics.push_back(name);
      }
    }
    objects.push_back({{"name", o.name}, {"static", statics}, {"dynamic", dynamics}});
  }
  return {{"objects", objects}, {"surface_variables", p.surface_variable_names()}};
}

namespace {

// Table I of one (trial, setting): the learning period runtime::RunTrial runs for it.
p2p::Result<nlohmann::json> Survey(pong::client::Client& client, const runtime::TrialSpec& spec,
                                   const Task& t, const std::string& setting) {
  auto world =
      client.CreateWorld(runtime::ToProto(spec.world_overrides), spec.world_seed, spec.frames);
  if (!world.ok()) return world.status();
  runtime::LockStepChannel steps(client);
  runtime::WorldChannel channel(steps, client.endpoint());
  runtime::ClientWorld pixels(channel, world->world_id());
  p2p::Rng babble(p2p::DeriveSeed(spec.agent_seed, "perception"));
  auto learned = perception::LearnPerception(pixels, babble, spec.perception);
  // A lost server has no world to close, and waiting for its reply would only delay the rerun.
  if (learned.ok() || !runtime::LostServer(learned.status())) {
    (void)client.CloseWorld(world->world_id());
  }
  nlohmann::json record = {{"setting", setting}, {"trial", t.trial}};
  if (learned.ok()) {
    record.update(PerceivedTableJson(**learned));
    record["error"] = "";
  } else if (learned.status().code() == p2p::StatusCode::kFailedPrecondition ||
             learned.status().code() == p2p::StatusCode::kInvalidArgument) {
    record["error"] = learned.status().message();
    record["objects"] = nlohmann::json::array();
    record["surface_variables"] = nlohmann::json::array();
  } else {
    return learned.status();
  }
  return record;
}

p2p::Result<nlohmann::json> LoadRecord(const fs::path& path, const Task& t,
                                       const std::string& setting) {
  auto text = analysis::ReadFile(path);
  if (!text.ok()) return text.status();
  auto record = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (record.is_discarded() || !record.is_object() || record.value("setting", "") != setting ||
      record.value("trial", -1) != t.trial || !record.contains("objects") ||
      !record.contains("surface_variables") || !record.contains("error")) {
    return p2p::Status(p2p::StatusCode::kDataLoss,
                       fmt::format("{}: not the perception record of trial {} of setting '{}'; "
                                   "delete it to survey that trial again",
                                   path.string(), t.trial, setting));
  }
  return record;
}

}  // namespace

p2p::Status SurveyPerception(const ExperimentConfig& config, const fs::path& out_dir,
                             const ConnectFunction& connect, int jobs,
                             const runtime::ServerLog& log) {
  const std::vector<Setting> settings = Settings(config);
  std::vector<Task> pending;
  for (const Task& t : ShardTasks(config, settings.size())) {
    std::error_code ec;
    if (!fs::exists(RecordPath(out_dir, t), ec)) pending.push_back(t);
  }
  if (pending.empty()) return p2p::Status::Ok();
  std::error_code ec;
  fs::create_directories(out_dir / kSurveyDir, ec);
  if (ec)
    return p2p::Unavailable(fmt::format("cannot create {}: {}", out_dir.string(), ec.message()));

  WorkQueue queue(pending.size());
  RunWorkers(queue, jobs, [&](int worker, WorkQueue& tasks) {
    auto servers = connect(worker);
    if (!servers.ok()) return tasks.Fail(0, servers.status());
    for (std::optional<size_t> next = tasks.Next(); next; next = tasks.Next()) {
      const size_t index = *next;
      const Task& t = pending[index];
      const Setting& setting = settings[static_cast<size_t>(t.setting)];
      const auto spec = MakeTrialSpec(config, SurveyArm(config, setting), t.trial);
      nlohmann::json record;
      auto s = runtime::RunWithFailover(
          *servers,
          fmt::format("the perception survey of trial {} of setting '{}'", t.trial, setting.name),
          [&](pong::client::Client& client) {
            auto surveyed = Survey(client, spec, t, setting.name);
            if (!surveyed.ok()) return surveyed.status();
            record = std::move(surveyed).value();
            return p2p::Status::Ok();
          },
          log);
      if (!s.ok()) return tasks.Fail(index, std::move(s));
      s = analysis::WriteFileAtomically(RecordPath(out_dir, t), record.dump(2) + "\n");
      if (!s.ok()) return tasks.Fail(index, std::move(s));
    }
  });
  return queue.first_error().value_or(p2p::Status::Ok());
}

p2p::Status CopySurvey(const std::vector<fs::path>& shard_dirs, const fs::path& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir / kSurveyDir, ec);
  if (ec)
    return p2p::Unavailable(fmt::format("cannot create {}: {}", out_dir.string(), ec.message()));
  for (const fs::path& dir : shard_dirs) {
    for (const auto& entry : fs::directory_iterator(dir / kSurveyDir, ec)) {
      if (entry.path().extension() != ".json") continue;
      auto text = analysis::ReadFile(entry.path());
      if (!text.ok()) return text.status();
      const fs::path target = out_dir / kSurveyDir / entry.path().filename();
      if (auto s = analysis::WriteFileAtomically(target, *text); !s.ok()) return s;
    }
  }
  return p2p::Status::Ok();
}

p2p::Result<nlohmann::json> SummarizeSurvey(const ExperimentConfig& config,
                                            const fs::path& out_dir) {
  const std::vector<Setting> settings = Settings(config);
  std::vector<Task> tasks = ShardTasks(config, settings.size());
  std::stable_sort(tasks.begin(), tasks.end(),
                   [](const Task& a, const Task& b) { return a.setting < b.setting; });
  nlohmann::json records = nlohmann::json::array();
  nlohmann::json summary = nlohmann::json::object();
  for (const Setting& s : settings) {
    summary[s.name] = {{"trials", 0}, {"failed", 0}, {"three_objects", 0}};
  }
  std::map<std::string, std::map<int, int>> objects_count;
  std::map<std::string, std::map<std::string, int>> variable_sets;
  for (const Task& t : tasks) {
    const std::string& name = settings[static_cast<size_t>(t.setting)].name;
    auto record = LoadRecord(RecordPath(out_dir, t), t, name);
    if (!record.ok()) return record.status();
    nlohmann::json& row = summary[name];
    row["trials"] = row["trials"].get<int>() + 1;
    if (!(*record)["error"].get<std::string>().empty()) {
      row["failed"] = row["failed"].get<int>() + 1;
    }
    const int objects = static_cast<int>((*record)["objects"].size());
    if (objects == 3) row["three_objects"] = row["three_objects"].get<int>() + 1;
    ++objects_count[name][objects];
    std::string variables;
    for (const auto& v : (*record)["surface_variables"]) {
      if (!variables.empty()) variables += ' ';
      variables += v.get<std::string>();
    }
    ++variable_sets[name][variables];
    records.push_back(std::move(record).value());
  }
  for (const Setting& s : settings) {
    nlohmann::json by_objects = nlohmann::json::object();
    for (const auto& [objects, count] : objects_count[s.name]) {
      by_objects[std::to_string(objects)] = count;
    }
    std::vector<std::pair<std::string, int>> sets(variable_sets[s.name].begin(),
                                                  variable_sets[s.name].end());
    std::stable_sort(sets.begin(), sets.end(),
                     [](const auto& a, const auto& b) { return a.second > b.second; });
    nlohmann::json found = nlohmann::json::array();
    for (const auto& [variables, count] : sets) {
      found.push_back({{"surface_variables", variables}, {"trials", count}});
    }
    summary[s.name]["trials_by_objects"] = std::move(by_objects);
    summary[s.name]["surface_variable_sets"] = std::move(found);
  }
  if (auto s = analysis::WriteFileAtomically(out_dir / "perception.json", records.dump(2) + "\n");
      !s.ok()) {
    return s;
  }
  return summary;
}

}  // namespace bootstrap::experiment
