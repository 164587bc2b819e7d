#include "agent/cli/dataset_recording.h"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <iterator>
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
