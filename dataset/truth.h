#pragma once

// The ground-truth pass of `pong-dataset add-truth`: replays a dataset's episodes on fresh
// worlds of a pong-server that serves ground truth (`pong-server --ground-truth`), as the
// replay check does (replay.h), and, on every frame that matches the recording, asks the
// server for the world's ground truth (GetGroundTruth). Each episode replayed as recorded to
// its end gains infos/truth/<object>/box and infos/truth/<object>/velocity (docs/DATASETS.md
// "Ground truth"); an episode that does not replay, or is not replayable, is left as it is.
// A tool beside the recording: the agent never asks for ground truth.

#include <cstdint>
#include <functional>
#include <string>

#include "pong/client/client.h"
#include "pong/common/status.h"

namespace pong::dataset {

struct TruthReport {
  int64_t episodes_with_truth = 0;  // replayed as recorded; their truth written
  int64_t frames = 0;               // ground truth read for so many frames of those
  int64_t episodes_without = 0;     // differing or not replayable: left without truth
};

// Adds ground truth to the dataset at `dataset_directory` (<root>/<dataset_id>), replacing
// truth written before. One line per episode left without on `log`. kFailedPrecondition when
// the server does not serve ground truth (start it with --ground-truth); the dataset's and the
// server's errors otherwise.
p2p::Result<TruthReport> AddTruth(const std::string& dataset_directory, client::Client& client,
                                  const std::function<void(const std::string&)>& log);

}  // namespace pong::dataset
