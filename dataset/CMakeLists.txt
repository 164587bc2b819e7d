# dataset/: episodes recorded as Minari-layout HDF5 datasets (docs/DATASETS.md). The library
# (writer, reader, metadata) links Debian's libhdf5 C API and nothing of the client; the tools
# over it use the client: pong-record (any world watched on a server's stream) and
# pong-dataset (replay check, merge of shards, summary).
add_library(pong_dataset hdf5.cc metadata.cc dataset_writer.cc dataset_reader.cc)
add_library(pong::dataset ALIAS pong_dataset)
target_link_libraries(pong_dataset
  PUBLIC p2p::common nlohmann_json::nlohmann_json PkgConfig::HDF5
  PRIVATE fmt::fmt p2p::warnings)

# The tools: replay, merge and the ground-truth pass over the C++ client.
add_library(pong_dataset_tools replay.cc merge.cc truth.cc)
add_library(pong::dataset_tools ALIAS pong_dataset_tools)
target_link_libraries(pong_dataset_tools
  PUBLIC pong::dataset pong::client
  PRIVATE fmt::fmt p2p::warnings)

add_executable(pong-dataset dataset_main.cc)
target_link_libraries(pong-dataset PRIVATE pong::dataset_tools CLI11::CLI11 fmt::fmt
                      p2p::warnings)

add_executable(pong-record record_main.cc)
target_link_libraries(pong-record PRIVATE pong::dataset pong::client pong::metrics CLI11::CLI11
                      fmt::fmt p2p::warnings)
