#include "dataset/merge.h"

#include <fmt/format.h>

#include <algorithm>
#include <tuple>

#include "dataset/dataset_reader.h"
#include "dataset/dataset_writer.h"

namespace pong::dataset {

p2p::Result<MergeReport> MergeDatasets(const std::vector<std::string>& sources,
                                       const std::string& out_root, const std::string& dataset_id) {
  if (sources.empty()) return p2p::InvalidArgument("merge needs at least one dataset");
  std::vector<DatasetReader> readers;
  for (const auto& source : sources) {
    auto reader = DatasetReader::Open(source);
    if (!reader.ok()) return reader.status();
    readers.push_back(std::move(reader).value());
  }
  const DatasetInfo& first = readers.front().info();
  for (size_t i = 1; i < readers.size(); ++i) {
    const DatasetInfo& other = readers[i].info();
    if (other.observations != first.observations || other.width != first.width ||
        other.height != first.height) {
      return p2p::InvalidArgument(fmt::format(
          "{} stores {} {} x {} observations, {} stores {} {} x {}: record the shards alike",
          sources[i], ObservationFormatName(other.observations), other.width, other.height,
          sources[0], ObservationFormatName(first.observations), first.width, first.height));
    }
  }
  // (unit, source, id) of every episode; the units come from the episodes' attributes.
  std::vector<std::tuple<int64_t, size_t, int64_t>> order;
  for (size_t source = 0; source < readers.size(); ++source) {
    for (int64_t id = 0; id < readers[source].episodes(); ++id) {
      auto e = readers[source].ReadEpisode(id);
      if (!e.ok()) return e.status();
      order.emplace_back(e->origin.unit, source, id);
    }
  }
  std::stable_sort(order.begin(), order.end());
  DatasetInfo info = first;
  if (!dataset_id.empty()) info.dataset_id = dataset_id;
  info.recorded_by = first.recorded_by + " (merged)";
  auto writer = DatasetWriter::Create(out_root, info);
  if (!writer.ok()) return writer.status();
  for (const auto& [unit, source, id] : order) {
    auto e = readers[source].ReadEpisode(id);
    if (!e.ok()) return e.status();
    if (auto s = (*writer)->WriteEpisode(*e); !s.ok()) return s;
  }
  return MergeReport{.episodes = (*writer)->total_episodes(),
                     .steps = (*writer)->total_steps(),
                     .directory = (*writer)->directory()};
}

}  // namespace pong::dataset
