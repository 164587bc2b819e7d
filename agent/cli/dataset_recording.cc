#include "agent/cli/dataset_recording.h"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <iterator>
#include <limits>
#include <span>
#include <utility>

namespace bootstrap::cli {

void AddDatasetFlags(CLI::App& command, DatasetFlags& flags) {
  command.add_option("--record-dataset", flags.root,
                     "Record every episode as a Minari-layout dataset under this root "
                     "directory (<root>/<dataset-id>/, docs/DATASETS.md)");
  command.add_option("--dataset-id", flags.dataset_id,
                     "--record-dataset: the dataset id (default pong/bootstrap-<agent>-v0)");
  command
      .add_option("--dataset-observations", flags.observations,
                  "--record-dataset: observations stored as 200 x 300 uint8 pixels (0/1) or "
                  "as the packed bits")
      ->capture_default_str()
      ->check(CLI::IsMember({"pixels", "packed"}));
  command.add_option("--dataset-author", flags.author, "--record-dataset: the author named");
}

p2p::Result<std::unique_ptr<pong::dataset::DatasetWriter>> OpenDataset(
    const DatasetFlags& flags, const std::string& agent_name, const std::string& program) {
  if (flags.root.empty()) return std::unique_ptr<pong::dataset::DatasetWriter>();
  auto format = pong::dataset::ParseObservationFormat(flags.observations);
  if (!format.ok()) return format.status();
  pong::dataset::DatasetInfo info;
  info.dataset_id =
      flags.dataset_id.empty() ? fmt::format("pong/bootstrap-{}-v0", agent_name) : flags.dataset_id;
  info.observations = *format;
  info.algorithm_name = "bootstrap " + agent_name;
  info.author = flags.author;
  info.recorded_by = program;
  auto writer = pong::dataset::DatasetWriter::Create(flags.root, info);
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
