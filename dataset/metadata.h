#pragma once

// A dataset's description (metadata.json) in Minari's terms: the standard's fields
// (docs/DATASETS.md lists each) and the project's own under "pong".

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "pong/common/status.h"

namespace pong::dataset {

// The Minari release whose dataset standard the files follow; metadata.json's minari_version
// (Minari's loader accepts datasets of the versions it lists as supported).
inline constexpr const char* kMinariVersion = "0.5.3";
inline constexpr const char* kMainDataFile = "main_data.hdf5";
inline constexpr const char* kMetadataFile = "metadata.json";

// How observations are stored.
enum class ObservationFormat {
  kPixels,  // (T + 1, height, width) uint8 of 0/1, Box(0, 1): PongEnv's "pixels"
  kPacked,  // (T + 1, ceil(height * width / 8)) uint8, Box(0, 255): the wire's PACKED_BITS
};
p2p::Result<ObservationFormat> ParseObservationFormat(const std::string& name);
const char* ObservationFormatName(ObservationFormat format);

struct DatasetInfo {
  // Minari's id syntax (namespace/)(env_name/)dataset_name(-v(version)): letters, digits,
  // '-', '_', '.', '/' separated parts, e.g. "pong/bootstrap-full-v0".
  std::string dataset_id;
  ObservationFormat observations = ObservationFormat::kPixels;
  int width = 300;             // px
  int height = 200;            // px
  std::string algorithm_name;  // the policy: "bootstrap full", "stream", "random", ...
  std::string author;
  std::string code_permalink = "https://github.com/pixels-to-policies/pixels-to-policies";
  std::string recorded_by;  // the program, e.g. "bootstrap-agent train"
  int gzip_level = 4;       // 0..9
};

// kInvalidArgument naming what is wrong with the id.
p2p::Status ValidateDatasetId(const std::string& id);

// The Gymnasium spaces as Minari serializes them (minari.serialization): a JSON string.
std::string ObservationSpaceJson(const DatasetInfo& info);
std::string ActionSpaceJson();
// A Gymnasium EnvSpec, as JSON text, naming pong_client's PongEnv.
std::string EnvSpecJson();

// metadata.json's content for `info` and the totals so far.
nlohmann::json MetadataJson(const DatasetInfo& info, int64_t total_episodes, int64_t total_steps);
// Reads DatasetInfo back from metadata.json's content (a merge keeps its sources' info).
p2p::Result<DatasetInfo> InfoFromMetadata(const nlohmann::json& metadata);

}  // namespace pong::dataset
