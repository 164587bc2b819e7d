#include "dataset/metadata.h"

#include <fmt/format.h>

namespace pong::dataset {

p2p::Result<ObservationFormat> ParseObservationFormat(const std::string& name) {
  if (name == "pixels") return ObservationFormat::kPixels;
  if (name == "packed") return ObservationFormat::kPacked;
  return p2p::InvalidArgument("observation format must be 'pixels' or 'packed', got '" + name +
                              "'");
}

const char* ObservationFormatName(ObservationFormat format) {
  return format == ObservationFormat::kPixels ? "pixels" : "packed";
}

p2p::Status ValidateDatasetId(const std::string& id) {
  if (id.empty()) return p2p::InvalidArgument("the dataset id is empty; e.g. pong/random-v0");
  size_t part_start = 0;
  for (size_t i = 0; i <= id.size(); ++i) {
    if (i == id.size() || id[i] == '/') {
      const std::string part = id.substr(part_start, i - part_start);
      if (part.empty() || part == "." || part == "..") {
        return p2p::InvalidArgument("dataset id '" + id +
                                    "' has an empty, '.' or '..' part; e.g. pong/random-v0");
      }
      part_start = i + 1;
      continue;
    }
    const char c = id[i];
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    if (!ok) {
      return p2p::InvalidArgument(fmt::format(
          "dataset id '{}' has '{}': use letters, digits, '-', '_', '.' and '/'", id, c));
    }
  }
  return p2p::Status::Ok();
}

std::string ObservationSpaceJson(const DatasetInfo& info) {
  // Box with low and high as full arrays, as minari.serialization writes them.
  const bool pixels = info.observations == ObservationFormat::kPixels;
  const size_t packed =
      (static_cast<size_t>(info.width) * static_cast<size_t>(info.height) + 7) / 8;
  nlohmann::json low;
  nlohmann::json high;
  std::vector<int64_t> shape;
  if (pixels) {
    const nlohmann::json zero_row(static_cast<size_t>(info.width), 0);
    const nlohmann::json one_row(static_cast<size_t>(info.width), 1);
    low = nlohmann::json(static_cast<size_t>(info.height), zero_row);
    high = nlohmann::json(static_cast<size_t>(info.height), one_row);
    shape = {info.height, info.width};
  } else {
    low = nlohmann::json(packed, 0);
    high = nlohmann::json(packed, 255);
    shape = {static_cast<int64_t>(packed)};
  }
  const nlohmann::json space = {
      {"type", "Box"}, {"dtype", "uint8"}, {"shape", shape}, {"low", low}, {"high", high}};
  return space.dump();
}

std::string ActionSpaceJson() {
  const nlohmann::json space = {{"type", "Discrete"}, {"dtype", "int64"}, {"start", 0}, {"n", 3}};
  return space.dump();
}

std::string EnvSpecJson() {
  const nlohmann::json spec = {{"id", "pong_client/Pong-v1"},
                               {"entry_point", "pong_client.env:PongEnv"},
                               {"reward_threshold", nullptr},
                               {"nondeterministic", false},
                               {"max_episode_steps", nullptr},
                               {"order_enforce", true},
                               {"disable_env_checker", true},
                               {"kwargs", nlohmann::json::object()},
                               {"additional_wrappers", nlohmann::json::array()},
                               {"vector_entry_point", "pong_client.vector_env:PongVectorEnv"}};
  return spec.dump();
}

nlohmann::json MetadataJson(const DatasetInfo& info, int64_t total_episodes, int64_t total_steps) {
  nlohmann::json authors = nlohmann::json::array();
  if (!info.author.empty()) authors.push_back(info.author);
  return {
      {"dataset_id", info.dataset_id},
      {"total_episodes", total_episodes},
      {"total_steps", total_steps},
      {"data_format", "hdf5"},
      {"jpeg_encoding", false},
      {"observation_space", ObservationSpaceJson(info)},
      {"action_space", ActionSpaceJson()},
      {"env_spec", EnvSpecJson()},
      {"algorithm_name", info.algorithm_name},
      {"author", authors},
      {"author_email", nlohmann::json::array()},
      {"code_permalink", info.code_permalink},
      {"minari_version", kMinariVersion},
      {"requirements", nlohmann::json::array({"pong_client"})},
      {"pong",
       {{"observation_format", ObservationFormatName(info.observations)},
        {"frame_width", info.width},
        {"frame_height", info.height},
        {"recorded_by", info.recorded_by},
        {"gzip_level", info.gzip_level}}},
  };
}

p2p::Result<DatasetInfo> InfoFromMetadata(const nlohmann::json& metadata) {
  try {
    DatasetInfo info;
    info.dataset_id = metadata.at("dataset_id").get<std::string>();
    const auto& pong = metadata.at("pong");
    auto format = ParseObservationFormat(pong.at("observation_format").get<std::string>());
    if (!format.ok()) return format.status();
    info.observations = *format;
    info.width = pong.at("frame_width").get<int>();
    info.height = pong.at("frame_height").get<int>();
    info.recorded_by = pong.value("recorded_by", "");
    info.gzip_level = pong.value("gzip_level", 4);
    info.algorithm_name = metadata.value("algorithm_name", "");
    info.code_permalink = metadata.value("code_permalink", "");
    const auto& authors = metadata.value("author", nlohmann::json::array());
    if (authors.is_array() && !authors.empty()) info.author = authors[0].get<std::string>();
    return info;
  } catch (const nlohmann::json::exception& e) {
    return p2p::Status(
        p2p::StatusCode::kDataLoss,
        std::string("metadata.json lacks a field of this project's datasets: ") + e.what());
  }
}

}  // namespace pong::dataset
