#include "dataset/dataset_writer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <utility>

#include "dataset/hdf5.h"
#include "pong/common/check.h"

namespace pong::dataset {
namespace {

namespace fs = std::filesystem;

// Frames per chunk of `observations`: ~480 KB of pixels, gzip-compressed as one block.
constexpr size_t kFrameChunkRows = 8;
// Rows per chunk of the per-step columns.
constexpr size_t kStepChunkRows = 1024;

// Writes `text` to `path` through a temporary file renamed over it, so a reader (or a kill)
// sees the old file or the new one, never half of one.
p2p::Status ReplaceFile(const fs::path& path, const std::string& text) {
  const fs::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) return p2p::DataLoss("cannot write " + temporary.string());
  }
  std::error_code error;
  fs::rename(temporary, path, error);
  if (error) return p2p::DataLoss("cannot replace " + path.string() + ": " + error.message());
  return p2p::Status::Ok();
}

// Writes `columns` under `infos` (an episode's infos/ group, of an episode of `steps` steps),
// replacing datasets of the same paths.
p2p::Status WriteInfoColumns(hid_t infos, const std::vector<InfoColumn>& columns, size_t steps,
                             int level, hid_t bool_type) {
  for (const InfoColumn& column : columns) {
    if (column.rows != steps + 1 && column.rows != steps) {
      return p2p::Status(
          p2p::StatusCode::kInternal,
          fmt::format("infos/{} has {} rows; an episode of {} steps has {} frames and {} steps",
                      column.path, column.rows, steps, steps + 1, steps));
    }
    P2P_CHECK(column.bytes.size() ==
              column.rows * column.row_elements() * InfoColumn::ElementSize(column.type));
    const size_t slash = column.path.rfind('/');
    const std::string leaf =
        slash == std::string::npos ? column.path : column.path.substr(slash + 1);
    auto parent = h5::OpenOrCreateGroups(
        infos, slash == std::string::npos ? "" : column.path.substr(0, slash));
    if (!parent.ok()) return parent.status();
    if (H5Lexists(parent->get(), leaf.c_str(), H5P_DEFAULT) > 0 &&
        H5Ldelete(parent->get(), leaf.c_str(), H5P_DEFAULT) < 0) {
      return p2p::DataLoss("cannot replace infos/" + column.path);
    }
    const std::vector<hsize_t> shape(column.row_shape.begin(), column.row_shape.end());
    if (auto s = h5::WriteDataset(parent->get(), leaf, h5::InfoColumnType(column.type, bool_type),
                                  column.rows, shape, kStepChunkRows, level, column.bytes.data());
        !s.ok()) {
      return s;
    }
  }
  return p2p::Status::Ok();
}

void Unpack(std::span<const uint8_t> packed, size_t pixels, uint8_t* out) {
  for (size_t i = 0; i < pixels; ++i) out[i] = (packed[i >> 3] >> (7 - (i & 7))) & 1;
}

}  // namespace

struct DatasetWriter::File {
  std::string path;
  h5::Handle file;
  h5::Handle bool_type = h5::BoolType();
};

p2p::Result<std::unique_ptr<DatasetWriter>> DatasetWriter::Create(const std::string& root,
                                                                  const DatasetInfo& info) {
  if (auto s = ValidateDatasetId(info.dataset_id); !s.ok()) return s;
  if (info.width <= 0 || info.height <= 0) {
    return p2p::InvalidArgument(
        fmt::format("frame size {} x {} is not positive", info.width, info.height));
  }
  if (info.gzip_level < 0 || info.gzip_level > 9) {
    return p2p::InvalidArgument(fmt::format("gzip level {} is not in 0..9", info.gzip_level));
  }
  const fs::path directory = fs::path(root) / info.dataset_id;
  const fs::path data = directory / "data";
  const fs::path main = data / kMainDataFile;
  if (fs::exists(main) || fs::exists(directory / kMetadataFile)) {
    return p2p::FailedPrecondition("dataset " + directory.string() +
                                   " exists already: choose another dataset id or remove it");
  }
  std::error_code error;
  fs::create_directories(data, error);
  if (error) return p2p::DataLoss("cannot create " + data.string() + ": " + error.message());
  std::unique_ptr<File> file;
  {
    const std::lock_guard lock(h5::LibraryMutex());
    h5::Quiet();
    file = std::make_unique<File>();
    file->path = main.string();
    file->file =
        h5::Handle(H5Fcreate(file->path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file->file.valid()) {
      file.reset();
      return p2p::DataLoss("cannot create " + main.string());
    }
  }
  std::unique_ptr<DatasetWriter> writer(
      new DatasetWriter(directory.string(), info, std::move(file)));
  if (auto s = writer->WriteMetadata(); !s.ok()) return s;
  return writer;
}

DatasetWriter::DatasetWriter(std::string directory, DatasetInfo info, std::unique_ptr<File> file)
    : directory_(std::move(directory)),
      info_(std::move(info)),
      file_(std::move(file)),
      metadata_(MetadataJson(info_, 0, 0)) {}

DatasetWriter::~DatasetWriter() {
  // An episode still open is kept (cut short unless its last step ended it); an error here
  // has no one to go to, and the episodes before it are on disk already.
  if (open_) (void)Finish();
  const std::lock_guard lock(h5::LibraryMutex());
  file_.reset();
}

p2p::Status DatasetWriter::BeginEpisode(const EpisodeOrigin& origin,
                                        std::optional<uint64_t> reset_seed, uint32_t world_episode,
                                        p2p::BitFrameView first_frame) {
  if (first_frame.width() != info_.width || first_frame.height() != info_.height) {
    return p2p::InvalidArgument(fmt::format("a {} x {} frame in a dataset of {} x {} frames",
                                            first_frame.width(), first_frame.height(), info_.width,
                                            info_.height));
  }
  if (auto s = Finish(); !s.ok()) return s;
  Episode& e = episode_;
  e.origin = origin;
  e.reset_seed = reset_seed;
  e.world_episode = world_episode;
  e.cut_short = false;
  e.width = info_.width;
  e.height = info_.height;
  e.frames.assign(first_frame.bytes().begin(), first_frame.bytes().end());
  e.actions.clear();
  e.rewards.clear();
  e.terminations.clear();
  e.truncations.clear();
  e.world_steps.assign(1, 0);
  e.infos.clear();
  e.int_attributes.clear();
  e.string_attributes.clear();
  open_ = true;
  return p2p::Status::Ok();
}

void DatasetWriter::AddStep(int action, p2p::BitFrameView frame, double reward, bool terminated,
                            bool truncated, uint32_t world_step) {
  P2P_CHECK_MSG(open_, "AddStep outside an episode");
  P2P_CHECK(frame.width() == info_.width && frame.height() == info_.height);
  Episode& e = episode_;
  e.frames.insert(e.frames.end(), frame.bytes().begin(), frame.bytes().end());
  e.actions.push_back(action);
  e.rewards.push_back(reward);
  e.terminations.push_back(terminated ? 1 : 0);
  e.truncations.push_back(truncated ? 1 : 0);
  e.world_steps.push_back(world_step);
}

InfoColumn& DatasetWriter::Info(const std::string& path, InfoColumn::Type type,
                                std::vector<size_t> row_shape) {
  P2P_CHECK_MSG(open_, "Info outside an episode");
  for (InfoColumn& column : episode_.infos) {
    if (column.path == path) {
      P2P_CHECK(column.type == type && column.row_shape == row_shape);
      return column;
    }
  }
  episode_.infos.push_back(InfoColumn{
      .path = path, .type = type, .row_shape = std::move(row_shape), .rows = 0, .bytes = {}});
  return episode_.infos.back();
}

template <typename T>
p2p::Status DatasetWriter::SetWrittenAttribute(int64_t id, const std::string& name,
                                               const T& value) {
  const std::string group_name = fmt::format("episode_{}", id);
  const std::lock_guard lock(h5::LibraryMutex());
  if (id < 0 || id >= total_episodes_) {
    return p2p::NotFound(fmt::format("{}: {} is not written", file_->path, group_name));
  }
  h5::Handle group(H5Gopen2(file_->file.get(), group_name.c_str(), H5P_DEFAULT), H5Gclose);
  p2p::Status s = group.valid() ? h5::WriteAttribute(group.get(), name, value)
                                : p2p::DataLoss("the group does not open");
  if (s.ok() && H5Fflush(file_->file.get(), H5F_SCOPE_GLOBAL) < 0)
    s = p2p::DataLoss("flush failed");
  if (!s.ok())
    return p2p::DataLoss(fmt::format("{}: {}: {}", file_->path, group_name, s.message()));
  return s;
}

p2p::Status DatasetWriter::SetAttribute(int64_t id, const std::string& name, int64_t value) {
  if (open_ && id == total_episodes_) {
    episode_.int_attributes.emplace_back(name, value);
    return p2p::Status::Ok();
  }
  return SetWrittenAttribute(id, name, value);
}

p2p::Status DatasetWriter::SetAttribute(int64_t id, const std::string& name,
                                        const std::string& value) {
  if (open_ && id == total_episodes_) {
    episode_.string_attributes.emplace_back(name, value);
    return p2p::Status::Ok();
  }
  return SetWrittenAttribute(id, name, value);
}

p2p::Status DatasetWriter::Finish() {
  if (!open_) return p2p::Status::Ok();
  const bool ended = !episode_.actions.empty() &&
                     (episode_.terminations.back() != 0 || episode_.truncations.back() != 0);
  return EndEpisode(/*cut_short=*/!ended);
}

p2p::Status DatasetWriter::EndEpisode(bool cut_short) {
  P2P_CHECK_MSG(open_, "EndEpisode outside an episode");
  open_ = false;
  episode_.cut_short = cut_short;
  if (cut_short && !episode_.truncations.empty()) episode_.truncations.back() = 1;
  return WriteEpisode(episode_);
}

p2p::Status DatasetWriter::WriteEpisode(const Episode& e) {
  const std::lock_guard lock(h5::LibraryMutex());
  const int64_t id = total_episodes_;
  const std::string name = fmt::format("episode_{}", id);
  const auto fail = [&](const p2p::Status& s) {
    return p2p::DataLoss(fmt::format("{}: {}: {}", file_->path, name, s.message()));
  };
  const size_t steps = e.steps();
  const size_t frame_bytes = p2p::PackedSize(info_.width, info_.height);
  P2P_CHECK(e.frames.size() == (steps + 1) * frame_bytes && e.rewards.size() == steps &&
            e.terminations.size() == steps && e.truncations.size() == steps &&
            e.world_steps.size() == steps + 1);
  h5::Handle group(
      H5Gcreate2(file_->file.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!group.valid()) return fail(p2p::DataLoss("cannot create the group"));
  const hid_t g = group.get();

  // Minari's episode attributes, then the project's (docs/DATASETS.md).
  p2p::Status s = h5::WriteAttribute(g, "id", id);
  const auto also = [&s](p2p::Status next) {
    if (s.ok()) s = std::move(next);
  };
  also(h5::WriteAttribute(g, "total_steps", static_cast<int64_t>(steps)));
  if (e.reset_seed) also(h5::WriteAttribute(g, "seed", *e.reset_seed));
  if (steps > 0) {
    const double sum = std::accumulate(e.rewards.begin(), e.rewards.end(), 0.0);
    const double mean = sum / static_cast<double>(steps);
    double squares = 0;
    for (double r : e.rewards) squares += (r - mean) * (r - mean);
    also(h5::WriteAttribute(g, "rewards_sum", sum));
    also(h5::WriteAttribute(g, "rewards_mean", mean));
    also(h5::WriteAttribute(g, "rewards_std", std::sqrt(squares / static_cast<double>(steps))));
    also(h5::WriteAttribute(g, "rewards_max",
                            *std::max_element(e.rewards.begin(), e.rewards.end())));
    also(h5::WriteAttribute(g, "rewards_min",
                            *std::min_element(e.rewards.begin(), e.rewards.end())));
  }
  also(h5::WriteAttribute(g, "world_key", e.origin.world_key));
  also(h5::WriteAttribute(g, "world_seed", e.origin.world_seed));
  also(h5::WriteAttribute(g, "world_config", e.origin.world_config));
  also(h5::WriteAttribute(g, "replayable", static_cast<int64_t>(e.origin.replayable ? 1 : 0)));
  also(h5::WriteAttribute(g, "unit", e.origin.unit));
  also(h5::WriteAttribute(g, "world_episode", static_cast<int64_t>(e.world_episode)));
  also(h5::WriteAttribute(g, "cut_short", static_cast<int64_t>(e.cut_short ? 1 : 0)));
  for (const auto& [key, value] : e.int_attributes) also(h5::WriteAttribute(g, key, value));
  for (const auto& [key, value] : e.string_attributes) also(h5::WriteAttribute(g, key, value));
  if (!s.ok()) return fail(s);

  const int level = info_.gzip_level;
  if (info_.observations == ObservationFormat::kPixels) {
    const size_t pixels = static_cast<size_t>(info_.width) * static_cast<size_t>(info_.height);
    pixels_.resize((steps + 1) * pixels);
    for (size_t i = 0; i <= steps; ++i) {
      Unpack(std::span(e.frames).subspan(i * frame_bytes, frame_bytes), pixels,
             pixels_.data() + i * pixels);
    }
    const hsize_t shape[] = {static_cast<hsize_t>(info_.height), static_cast<hsize_t>(info_.width)};
    also(h5::WriteDataset(g, "observations", H5T_NATIVE_UINT8, steps + 1, shape, kFrameChunkRows,
                          level, pixels_.data()));
  } else {
    const hsize_t shape[] = {static_cast<hsize_t>(frame_bytes)};
    also(h5::WriteDataset(g, "observations", H5T_NATIVE_UINT8, steps + 1, shape,
                          kFrameChunkRows * 8, level, e.frames.data()));
  }
  also(h5::WriteDataset(g, "actions", H5T_NATIVE_INT64, steps, {}, kStepChunkRows, level,
                        e.actions.data()));
  also(h5::WriteDataset(g, "rewards", H5T_NATIVE_DOUBLE, steps, {}, kStepChunkRows, level,
                        e.rewards.data()));
  also(h5::WriteDataset(g, "terminations", file_->bool_type.get(), steps, {}, kStepChunkRows, level,
                        e.terminations.data()));
  also(h5::WriteDataset(g, "truncations", file_->bool_type.get(), steps, {}, kStepChunkRows, level,
                        e.truncations.data()));
  if (!s.ok()) return fail(s);
  h5::Handle infos(H5Gcreate2(g, "infos", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!infos.valid()) return fail(p2p::DataLoss("cannot create group 'infos'"));
  std::vector<int64_t> world_episode(steps + 1, e.world_episode);
  also(h5::WriteDataset(infos.get(), "world_step", H5T_NATIVE_INT64, steps + 1, {}, kStepChunkRows,
                        level, e.world_steps.data()));
  also(h5::WriteDataset(infos.get(), "world_episode", H5T_NATIVE_INT64, steps + 1, {},
                        kStepChunkRows, level, world_episode.data()));
  also(WriteInfoColumns(infos.get(), e.infos, steps, level, file_->bool_type.get()));
  if (!s.ok()) return fail(s);
  infos.Reset();
  group.Reset();
  if (H5Fflush(file_->file.get(), H5F_SCOPE_GLOBAL) < 0) return fail(p2p::DataLoss("flush failed"));
  ++total_episodes_;
  total_steps_ += static_cast<int64_t>(steps);
  return WriteMetadata();
}

p2p::Status WriteEpisodeInfos(
    const std::string& dataset_directory,
    const std::vector<std::pair<int64_t, std::vector<InfoColumn>>>& episodes, int gzip_level) {
  const std::lock_guard lock(h5::LibraryMutex());
  h5::Quiet();
  const std::string path = (fs::path(dataset_directory) / "data" / kMainDataFile).string();
  h5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) return p2p::DataLoss("cannot open " + path + " for writing");
  const h5::Handle bool_type = h5::BoolType();
  for (const auto& [id, columns] : episodes) {
    const std::string name = fmt::format("episode_{}", id);
    const auto fail = [&](const p2p::Status& s) {
      return p2p::DataLoss(fmt::format("{}: {}: {}", path, name, s.message()));
    };
    h5::Handle group(H5Gopen2(file.get(), name.c_str(), H5P_DEFAULT), H5Gclose);
    if (!group.valid()) return fail(p2p::DataLoss("the group does not open"));
    auto steps = h5::ReadIntAttribute(group.get(), "total_steps");
    if (!steps.ok()) return fail(steps.status());
    auto infos = h5::OpenOrCreateGroups(group.get(), "infos");
    if (!infos.ok()) return fail(infos.status());
    if (auto s = WriteInfoColumns(infos->get(), columns, static_cast<size_t>(*steps), gzip_level,
                                  bool_type.get());
        !s.ok()) {
      return fail(s);
    }
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) return fail(p2p::DataLoss("flush failed"));
  }
  return p2p::Status::Ok();
}

p2p::Status DatasetWriter::WriteMetadata() {
  metadata_["total_episodes"] = total_episodes_;
  metadata_["total_steps"] = total_steps_;
  return ReplaceFile(fs::path(directory_) / kMetadataFile, metadata_.dump(2) + "\n");
}

}  // namespace pong::dataset
