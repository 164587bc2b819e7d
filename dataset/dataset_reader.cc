#include "dataset/dataset_reader.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <utility>

namespace pong::dataset {
namespace {

namespace fs = std::filesystem;

// Reads one-dimensional dataset `name` of `rows` elements.
template <typename T>
p2p::Status ReadColumn(hid_t group, const std::string& name, hid_t type, size_t rows,
                       std::vector<T>& out) {
  auto shape = h5::DatasetShape(group, name);
  if (!shape.ok()) return shape.status();
  if (shape->size() != 1 || (*shape)[0] != rows) {
    return p2p::DataLoss(fmt::format("dataset '{}' has {} dimension(s) and {} rows; expected ({},)",
                                     name, shape->size(), shape->empty() ? 0 : (*shape)[0], rows));
  }
  out.resize(rows);
  if (rows == 0) return p2p::Status::Ok();
  return h5::ReadDataset(group, name, type, out.data());
}

// The attributes every episode has (Minari's and the project's); the others are extras.
bool KnownAttribute(const std::string& name) {
  static const char* const kKnown[] = {
      "id",           "total_steps", "seed",        "rewards_sum",   "rewards_mean",
      "rewards_std",  "rewards_max", "rewards_min", "world_key",     "world_seed",
      "world_config", "replayable",  "unit",        "world_episode", "cut_short"};
  for (const char* known : kKnown) {
    if (name == known) return true;
  }
  return false;
}

herr_t CollectAttribute(hid_t location, const char* name, const H5A_info_t*, void* data) {
  auto& e = *static_cast<Episode*>(data);
  if (KnownAttribute(name)) return 0;
  h5::Handle attribute(H5Aopen(location, name, H5P_DEFAULT), H5Aclose);
  h5::Handle type(H5Aget_type(attribute.get()), H5Tclose);
  const H5T_class_t kind = H5Tget_class(type.get());
  if (kind == H5T_INTEGER) {
    auto value = h5::ReadIntAttribute(location, name);
    if (value.ok()) e.int_attributes.emplace_back(name, *value);
  } else if (kind == H5T_STRING) {
    auto value = h5::ReadStringAttribute(location, name);
    if (value.ok()) e.string_attributes.emplace_back(name, *value);
  }
  return 0;
}

// The column type of an infos/ dataset's file type; nullopt for a type the reader does not take.
std::optional<InfoColumn::Type> ColumnType(hid_t type) {
  const size_t size = H5Tget_size(type);
  switch (H5Tget_class(type)) {
    case H5T_INTEGER: {
      const bool is_signed = H5Tget_sign(type) == H5T_SGN_2;
      if (size == 1) return is_signed ? InfoColumn::Type::kInt8 : InfoColumn::Type::kUint8;
      if (size == 4 && is_signed) return InfoColumn::Type::kInt32;
      if (size == 8 && is_signed) return InfoColumn::Type::kInt64;
      return std::nullopt;
    }
    case H5T_FLOAT:
      if (size == 4) return InfoColumn::Type::kFloat32;
      if (size == 8) return InfoColumn::Type::kFloat64;
      return std::nullopt;
    case H5T_ENUM:
      if (size == 1) return InfoColumn::Type::kBool;
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

// Reads every dataset under `group` (infos/ or a group in it) into `out`, depth first by name;
// `prefix` is the group's path under infos/ ("" for infos/ itself, whose world_step and
// world_episode are the episode's own fields).
p2p::Status ReadInfos(hid_t group, const std::string& prefix, hid_t bool_type,
                      std::vector<InfoColumn>& out) {
  struct Names {
    std::vector<std::string> names;
  } names;
  hsize_t position = 0;
  if (H5Literate(
          group, H5_INDEX_NAME, H5_ITER_INC, &position,
          [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
            static_cast<Names*>(data)->names.emplace_back(name);
            return 0;
          },
          &names) < 0) {
    return p2p::DataLoss("group 'infos/" + prefix + "' does not list");
  }
  const std::string parent = prefix.empty() ? "" : prefix + "/";
  for (const std::string& name : names.names) {
    const std::string path = parent + name;
    if (prefix.empty() && (name == "world_step" || name == "world_episode")) continue;
    H5O_info_t object;
    if (H5Oget_info_by_name(group, name.c_str(), &object, H5P_DEFAULT) < 0) {
      return p2p::DataLoss("'infos/" + path + "' is unreadable");
    }
    if (object.type == H5O_TYPE_GROUP) {
      h5::Handle child(H5Gopen2(group, name.c_str(), H5P_DEFAULT), H5Gclose);
      if (!child.valid()) return p2p::DataLoss("group 'infos/" + path + "' does not open");
      if (auto s = ReadInfos(child.get(), path, bool_type, out); !s.ok()) return s;
      continue;
    }
    if (object.type != H5O_TYPE_DATASET) continue;
    h5::Handle dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!dataset.valid()) return p2p::DataLoss("dataset 'infos/" + path + "' does not open");
    h5::Handle file_type(H5Dget_type(dataset.get()), H5Tclose);
    const auto type = ColumnType(file_type.get());
    if (!type) {
      return p2p::DataLoss(
          "dataset 'infos/" + path +
          "' has an element type the reader does not take (int8, uint8, int32, int64, "
          "float32, float64 or bool)");
    }
    auto shape = h5::DatasetShape(group, name);
    if (!shape.ok()) return shape.status();
    if (shape->empty())
      return p2p::DataLoss("dataset 'infos/" + path + "' is a scalar, not per step");
    InfoColumn column{.path = path,
                      .type = *type,
                      .row_shape = std::vector<size_t>(shape->begin() + 1, shape->end()),
                      .rows = static_cast<size_t>((*shape)[0]),
                      .bytes = {}};
    column.bytes.resize(column.rows * column.row_elements() * InfoColumn::ElementSize(*type));
    if (!column.bytes.empty()) {
      if (auto s = h5::ReadDataset(group, name, h5::InfoColumnType(*type, bool_type),
                                   column.bytes.data());
          !s.ok()) {
        return p2p::DataLoss("infos/" + path + ": " + s.message());
      }
    }
    out.push_back(std::move(column));
  }
  return p2p::Status::Ok();
}

void Pack(const uint8_t* pixels, size_t count, uint8_t* out) {
  for (size_t i = 0; i < count; ++i) {
    if (pixels[i] != 0) out[i >> 3] |= static_cast<uint8_t>(0x80u >> (i & 7));
  }
}

}  // namespace

p2p::Result<DatasetReader> DatasetReader::Open(const std::string& dataset_directory) {
  h5::Quiet();
  DatasetReader reader;
  const fs::path directory(dataset_directory);
  const fs::path metadata_path = directory / kMetadataFile;
  std::ifstream in(metadata_path);
  if (!in) {
    return p2p::NotFound(metadata_path.string() +
                         " does not exist: give a dataset directory <root>/<dataset_id>");
  }
  try {
    in >> reader.metadata_;
  } catch (const nlohmann::json::exception& e) {
    return p2p::DataLoss(metadata_path.string() + " is not JSON: " + e.what());
  }
  auto info = InfoFromMetadata(reader.metadata_);
  if (!info.ok()) return p2p::DataLoss(metadata_path.string() + ": " + info.status().message());
  reader.info_ = *info;
  reader.path_ = (directory / "data" / kMainDataFile).string();
  if (!fs::exists(reader.path_)) return p2p::NotFound(reader.path_ + " does not exist");
  if (H5Fis_hdf5(reader.path_.c_str()) <= 0) {
    return p2p::DataLoss(reader.path_ + " is not an HDF5 file (truncated or corrupt)");
  }
  reader.file_ = h5::Handle(H5Fopen(reader.path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!reader.file_.valid()) {
    return p2p::DataLoss(reader.path_ + " does not open as HDF5 (truncated or corrupt)");
  }
  int64_t n = 0;
  while (H5Lexists(reader.file_.get(), fmt::format("episode_{}", n).c_str(), H5P_DEFAULT) > 0) {
    ++n;
  }
  reader.episodes_ = n;
  return reader;
}

p2p::Result<Episode> DatasetReader::ReadEpisode(int64_t id) const {
  const std::string name = fmt::format("episode_{}", id);
  const auto fail = [&](const p2p::Status& s) {
    return p2p::DataLoss(fmt::format("{}: {}: {}", path_, name, s.message()));
  };
  if (id < 0 || id >= episodes_) {
    return p2p::NotFound(
        fmt::format("{}: {} does not exist ({} episodes)", path_, name, episodes_));
  }
  h5::Handle group(H5Gopen2(file_.get(), name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.valid()) return fail(p2p::DataLoss("the group does not open"));
  const hid_t g = group.get();
  Episode e;
  e.width = info_.width;
  e.height = info_.height;
  auto steps = h5::ReadIntAttribute(g, "total_steps");
  if (!steps.ok()) return fail(steps.status());
  if (*steps < 0) return fail(p2p::DataLoss("total_steps is negative"));
  const auto rows = static_cast<size_t>(*steps);
  if (h5::HasAttribute(g, "seed")) {
    auto seed = h5::ReadUintAttribute(g, "seed");
    if (!seed.ok()) return fail(seed.status());
    e.reset_seed = *seed;
  }
  auto key = h5::ReadStringAttribute(g, "world_key");
  auto world_seed = h5::ReadUintAttribute(g, "world_seed");
  auto config = h5::ReadStringAttribute(g, "world_config");
  auto replayable = h5::ReadIntAttribute(g, "replayable");
  auto unit = h5::ReadIntAttribute(g, "unit");
  auto world_episode = h5::ReadIntAttribute(g, "world_episode");
  auto cut_short = h5::ReadIntAttribute(g, "cut_short");
  for (const p2p::Status* s :
       {&key.status(), &world_seed.status(), &config.status(), &replayable.status(), &unit.status(),
        &world_episode.status(), &cut_short.status()}) {
    if (!s->ok()) return fail(*s);
  }
  e.origin = EpisodeOrigin{.world_key = *key,
                           .world_seed = *world_seed,
                           .world_config = *config,
                           .replayable = *replayable != 0,
                           .unit = *unit};
  e.world_episode = static_cast<uint32_t>(*world_episode);
  e.cut_short = *cut_short != 0;
  hsize_t position = 0;
  H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &position, CollectAttribute, &e);

  const size_t frame_bytes = p2p::PackedSize(e.width, e.height);
  auto shape = h5::DatasetShape(g, "observations");
  if (!shape.ok()) return fail(shape.status());
  const bool pixels = info_.observations == ObservationFormat::kPixels;
  const std::vector<hsize_t> expected =
      pixels ? std::vector<hsize_t>{rows + 1, static_cast<hsize_t>(e.height),
                                    static_cast<hsize_t>(e.width)}
             : std::vector<hsize_t>{rows + 1, static_cast<hsize_t>(frame_bytes)};
  if (*shape != expected) {
    return fail(p2p::DataLoss(fmt::format("dataset 'observations' has shape ({}); expected ({})",
                                          fmt::join(*shape, ", "), fmt::join(expected, ", "))));
  }
  e.frames.assign((rows + 1) * frame_bytes, 0);
  if (pixels) {
    const size_t count = static_cast<size_t>(e.width) * static_cast<size_t>(e.height);
    std::vector<uint8_t> buffer((rows + 1) * count);
    if (auto s = h5::ReadDataset(g, "observations", H5T_NATIVE_UINT8, buffer.data()); !s.ok()) {
      return fail(s);
    }
    for (size_t i = 0; i <= rows; ++i) {
      Pack(buffer.data() + i * count, count, e.frames.data() + i * frame_bytes);
    }
  } else if (auto s = h5::ReadDataset(g, "observations", H5T_NATIVE_UINT8, e.frames.data());
             !s.ok()) {
    return fail(s);
  }
  const h5::Handle bool_type = h5::BoolType();
  p2p::Status s = ReadColumn(g, "actions", H5T_NATIVE_INT64, rows, e.actions);
  if (s.ok()) s = ReadColumn(g, "rewards", H5T_NATIVE_DOUBLE, rows, e.rewards);
  if (s.ok()) s = ReadColumn(g, "terminations", bool_type.get(), rows, e.terminations);
  if (s.ok()) s = ReadColumn(g, "truncations", bool_type.get(), rows, e.truncations);
  if (s.ok()) s = ReadColumn(g, "infos/world_step", H5T_NATIVE_INT64, rows + 1, e.world_steps);
  if (s.ok()) {
    h5::Handle infos(H5Gopen2(g, "infos", H5P_DEFAULT), H5Gclose);
    s = infos.valid() ? ReadInfos(infos.get(), "", bool_type.get(), e.infos)
                      : p2p::DataLoss("group 'infos' does not open");
  }
  if (!s.ok()) return fail(s);
  for (int64_t a : e.actions) {
    if (a < 0 || a > 2) return fail(p2p::DataLoss(fmt::format("action {} is not 0, 1 or 2", a)));
  }
  return e;
}

}  // namespace pong::dataset
