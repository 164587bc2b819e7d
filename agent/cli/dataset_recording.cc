#include "agent/cli/dataset_recording.h"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <filesystem>
#include <iterator>
#include <limits>
#include <span>
#include <utility>

#include "dataset/merge.h"

namespace bootstrap::cli {

void AddDatasetFlags(CLI::App& command, DatasetFlags& flags) {
  command.add_option("--record-dataset", flags.root,
                     "Record every episode as a Minari-layout dataset under this root "
                     "directory (<root>/<dataset-id>/, docs/DATASETS.md)");
  command.add_option("--dataset-id", flags.dataset_id,
                     "--record-dataset: the dataset id (default pong/bootstrap-<agent>-v0, an "
                     "experiment's pong/<experiment>-v0)");
  command
      .add_option("--dataset-observations", flags.observations,
                  "--record-dataset: observations stored as 200 x 300 uint8 pixels (0/1) or "
                  "as the packed bits")
      ->capture_default_str()
      ->check(CLI::IsMember({"pixels", "packed"}));
  command.add_option("--dataset-author", flags.author, "--record-dataset: the author named");
}

namespace {

namespace fs = std::filesystem;

p2p::Result<pong::dataset::DatasetInfo> FlagsInfo(const DatasetFlags& flags,
                                                  const std::string& default_id,
                                                  const std::string& algorithm,
                                                  const std::string& program) {
  auto format = pong::dataset::ParseObservationFormat(flags.observations);
  if (!format.ok()) return format.status();
  pong::dataset::DatasetInfo info;
  info.dataset_id = flags.dataset_id.empty() ? default_id : flags.dataset_id;
  if (auto s = pong::dataset::ValidateDatasetId(info.dataset_id); !s.ok()) {
    return p2p::InvalidArgument("--dataset-id: " + s.message());
  }
  info.observations = *format;
  info.algorithm_name = algorithm;
  info.author = flags.author;
  info.recorded_by = program;
  return info;
}

// One unit's recording into its part (ExperimentRecording).
class UnitRecorder final : public runtime::TrialRecorder {
 public:
  UnitRecorder(fs::path part, pong::dataset::DatasetInfo info, pong::dataset::EpisodeOrigin origin)
      : part_(std::move(part)), info_(std::move(info)), origin_(std::move(origin)) {}

  p2p::Result<runtime::StepChannel*> Begin(runtime::StepChannel& inner) override {
    channel_.reset();
    writer_.reset();
    std::error_code error;
    fs::remove_all(part_, error);  // an earlier start's episodes: this start records them again
    if (error) {
      return p2p::Status(p2p::StatusCode::kDataLoss, fmt::format("--record-dataset: cannot remove "
                                                                 "{}: {}",
                                                                 part_.string(), error.message()));
    }
    auto writer = pong::dataset::DatasetWriter::Create(part_.string(), info_);
    if (!writer.ok()) {
      return p2p::Status(writer.status().code(), "--record-dataset: " + writer.status().message());
    }
    writer_ = std::move(writer).value();
    channel_ = std::make_unique<RecordingChannel>(inner, *writer_, origin_);
    return channel_.get();
  }
  void Perceived(const telemetry::PerceivedFrame& frame) override {
    if (channel_) channel_->Perceived(frame);
  }
  void EpisodeEnded(const EpisodeRecord& record) override {
    if (channel_) channel_->Tag(record);
  }
  p2p::Status End(const p2p::Status& trial) override {
    p2p::Status s = channel_ ? channel_->status() : p2p::Status::Ok();
    if (writer_ && trial.ok() && s.ok()) s = writer_->Finish();
    if (writer_ && !trial.ok()) writer_->DiscardEpisode();
    channel_.reset();
    writer_.reset();
    return s;
  }

 private:
  fs::path part_;
  pong::dataset::DatasetInfo info_;
  pong::dataset::EpisodeOrigin origin_;
  std::unique_ptr<pong::dataset::DatasetWriter> writer_;
  std::unique_ptr<RecordingChannel> channel_;
};

}  // namespace

p2p::Result<std::unique_ptr<ExperimentRecording>> ExperimentRecording::Open(
    const DatasetFlags& flags, const std::string& experiment, int arms) {
  if (flags.root.empty()) return std::unique_ptr<ExperimentRecording>();
  auto info = FlagsInfo(flags, fmt::format("pong/{}-v0", experiment),
                        "bootstrap experiment " + experiment, "bootstrap-agent experiment");
  if (!info.ok()) return info.status();
  return std::unique_ptr<ExperimentRecording>(
      new ExperimentRecording(flags.root, std::move(info).value(), arms));
}

std::shared_ptr<runtime::TrialRecorder> ExperimentRecording::Unit(int trial, int arm,
                                                                  const runtime::TrialSpec& spec) {
  const int64_t unit = static_cast<int64_t>(trial) * arms_ + arm;
  return std::make_shared<UnitRecorder>(
      fs::path(root_) / "parts" / fmt::format("trial-{:06}-agent-{:02}", trial, arm), info_,
      TrialOrigin(spec, unit));
}

p2p::Result<std::string> ExperimentRecording::Finish(const experiment::ExperimentConfig& config,
                                                     int units_run) {
  const fs::path merged = fs::path(root_) / info_.dataset_id;
  std::error_code error;
  if (units_run == 0 && fs::exists(merged / pong::dataset::kMetadataFile, error)) {
    return merged.string();
  }
  std::vector<std::string> sources;
  std::string missing;
  for (int trial = 0; trial < config.trials; ++trial) {
    if (!config.shard.Owns(trial)) continue;
    for (int arm = 0; arm < arms_; ++arm) {
      const fs::path part = fs::path(root_) / "parts" /
                            fmt::format("trial-{:06}-agent-{:02}", trial, arm) / info_.dataset_id;
      if (fs::exists(part / pong::dataset::kMetadataFile, error)) {
        sources.push_back(part.string());
      } else {
        missing += fmt::format("{}trial {} of agent '{}'", missing.empty() ? "" : ", ", trial,
                               config.arms[static_cast<size_t>(arm)].name);
      }
    }
  }
  if (!missing.empty()) {
    return p2p::FailedPrecondition(
        fmt::format("--record-dataset: {} ran before without recording ({} has no part for "
                    "them): delete their unit files to run them again, or record into a new --out",
                    missing, root_));
  }
  fs::remove_all(merged, error);
  auto report = pong::dataset::MergeDatasets(sources, root_, info_.dataset_id);
  if (!report.ok()) {
    return p2p::Status(report.status().code(), "--record-dataset: " + report.status().message());
  }
  return report->directory;
}

p2p::Result<std::unique_ptr<pong::dataset::DatasetWriter>> OpenDataset(
    const DatasetFlags& flags, const std::string& agent_name, const std::string& program) {
  if (flags.root.empty()) return std::unique_ptr<pong::dataset::DatasetWriter>();
  auto info = FlagsInfo(flags, fmt::format("pong/bootstrap-{}-v0", agent_name),
                        "bootstrap " + agent_name, program);
  if (!info.ok()) return info.status();
  auto writer = pong::dataset::DatasetWriter::Create(flags.root, *info);
  if (!writer.ok())
    return p2p::Status(writer.status().code(), "--record-dataset: " + writer.status().message());
  return std::move(writer).value();
}

pong::dataset::EpisodeOrigin TrialOrigin(const runtime::TrialSpec& spec, int64_t unit) {
  std::string config;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  if (!google::protobuf::util::MessageToJsonString(runtime::ToProto(spec.world_overrides), &config,
                                                   options)
           .ok()) {
    config = "{}";
  }
  return pong::dataset::EpisodeOrigin{
      .world_key = fmt::format("unit-{}/world-seed-{}", unit, spec.world_seed),
      .world_seed = spec.world_seed,
      .world_config = config,
      .replayable = true,
      .unit = unit};
}

RecordingChannel::RecordingChannel(runtime::StepChannel& inner,
                                   pong::dataset::DatasetWriter& writer,
                                   pong::dataset::EpisodeOrigin origin, int64_t skip)
    : inner_(inner), writer_(writer), origin_(std::move(origin)), skip_(skip) {}

p2p::Status RecordingChannel::Reset(uint64_t world_id, std::optional<uint64_t> seed,
                                    pong::client::Observation& out) {
  p2p::Status s = inner_.Reset(world_id, seed, out);
  if (!s.ok()) return s;
  ++episodes_seen_;
  if (recording() && status_.ok()) {
    status_ = writer_.BeginEpisode(origin_, seed, out.episode, out.frame());
    unreported_.push_back({writer_.total_episodes(), seed.has_value()});
  }
  return s;
}

p2p::Status RecordingChannel::Step(uint64_t world_id, pong::client::Action action,
                                   pong::client::Observation& out) {
  p2p::Status s = inner_.Step(world_id, action, out);
  if (!s.ok()) return s;
  if (recording() && status_.ok() && writer_.in_episode()) {
    writer_.AddStep(static_cast<int>(action), out.frame(), out.reward, out.terminated,
                    out.truncated, out.step);
  }
  return s;
}

namespace {

std::string Join(std::span<const std::string> names) {
  std::string joined;
  for (const auto& name : names) {
    if (!joined.empty()) joined += ';';
    joined += name;
  }
  return joined;
}

}  // namespace

void RecordingChannel::Perceived(const telemetry::PerceivedFrame& frame) {
  if (!recording() || !status_.ok() || !writer_.in_episode()) return;
  using Type = pong::dataset::InfoColumn::Type;
  const size_t objects = frame.objects.size();
  if (frame.episode_start) {
    const int64_t id = writer_.total_episodes();
    status_ = writer_.SetAttribute(id, "objects", Join(frame.object_names));
    if (status_.ok()) {
      status_ = writer_.SetAttribute(id, "qualitative_variables", Join(frame.variables));
    }
  }
  box_row_.clear();
  centroid_row_.clear();
  tracked_row_.clear();
  for (const telemetry::TrackedObject& o : frame.objects) {
    box_row_.insert(box_row_.end(), {o.left, o.top, o.right, o.bottom});
    const double nan = std::numeric_limits<double>::quiet_NaN();
    centroid_row_.insert(centroid_row_.end(), {o.tracked ? o.x : nan, o.tracked ? o.y : nan});
    tracked_row_.push_back(o.tracked ? 1 : 0);
  }
  writer_.Info("objects/tracked", Type::kBool, {objects})
      .AddRow(std::span<const uint8_t>(tracked_row_));
  writer_.Info("objects/box", Type::kInt32, {objects, 4})
      .AddRow(std::span<const int32_t>(box_row_));
  writer_.Info("objects/centroid", Type::kFloat64, {objects, 2})
      .AddRow(std::span<const double>(centroid_row_));
  writer_.Info("qualitative", Type::kInt8, {frame.qualitative.size()}).AddRow(frame.qualitative);
}

void RecordingChannel::Tag(const EpisodeRecord& record) {
  if (!status_.ok() || unreported_.empty()) return;
  auto it = unreported_.end();
  while (it != unreported_.begin() && std::prev(it)->seeded) --it;
  const bool learning = it != unreported_.begin();
  const int64_t id = learning ? std::prev(it)->id : unreported_.front().id;
  unreported_.erase(unreported_.begin(), learning ? it : unreported_.begin() + 1);
  std::string variables;
  for (const auto& v : record.variables) {
    if (!variables.empty()) variables += ';';
    variables += v;
  }
  status_ = writer_.SetAttribute(id, "trial_episode", static_cast<int64_t>(record.episode));
  if (status_.ok()) status_ = writer_.SetAttribute(id, "hits", static_cast<int64_t>(record.hits));
  if (status_.ok()) status_ = writer_.SetAttribute(id, "variables", variables);
}

}  // namespace bootstrap::cli
