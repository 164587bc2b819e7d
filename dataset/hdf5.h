#pragma once

// Thin RAII over Debian's libhdf5 C API for the dataset writer and reader: an owned handle
// (hid_t) closed by its kind's H5?close, and the few typed reads and writes of attributes and
// one-dimensional or image datasets they need. Errors come back as Status values naming the
// object; HDF5's own error stack printing is switched off (Quiet()), so a corrupt file gives
// one clear message, never a page of library traces.

#include <hdf5.h>

#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dataset/episode.h"
#include "pong/common/status.h"

namespace pong::dataset::h5 {

// An owned HDF5 identifier. Move-only; closes with `close` (H5Fclose, H5Gclose, ...).
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { Reset(); }

  bool valid() const { return id_ >= 0; }
  hid_t get() const { return id_; }
  void Reset();

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// Debian's libhdf5 is built without thread safety: the dataset writers of an experiment's
// worker threads take this lock around every call into the library.
std::mutex& LibraryMutex();

// Switches off HDF5's automatic error printing for this process (idempotent).
void Quiet();

// The HDF5 type h5py reads as numpy.bool_: an enum {FALSE = 0, TRUE = 1} over int8.
Handle BoolType();

// Attributes of `object` (a file, group or dataset).
p2p::Status WriteAttribute(hid_t object, const std::string& name, int64_t value);
p2p::Status WriteAttribute(hid_t object, const std::string& name, uint64_t value);
p2p::Status WriteAttribute(hid_t object, const std::string& name, double value);
p2p::Status WriteAttribute(hid_t object, const std::string& name, const std::string& value);
bool HasAttribute(hid_t object, const std::string& name);
p2p::Result<int64_t> ReadIntAttribute(hid_t object, const std::string& name);
p2p::Result<uint64_t> ReadUintAttribute(hid_t object, const std::string& name);
p2p::Result<std::string> ReadStringAttribute(hid_t object, const std::string& name);

// A dataset of `rows` x `row_shape` elements of `type` (its first axis extendable, as h5py's
// maxshape=(None, ...)), chunked by `chunk_rows` rows, gzip-compressed at `gzip_level`
// (0 = none), written from `data` (rows * prod(row_shape) elements of `type`).
p2p::Status WriteDataset(hid_t group, const std::string& name, hid_t type, size_t rows,
                         std::span<const hsize_t> row_shape, size_t chunk_rows, int gzip_level,
                         const void* data);

// The group at `path` ('/'-separated) under `parent`, opened, or created with its parents.
p2p::Result<Handle> OpenOrCreateGroups(hid_t parent, const std::string& path);

// The shape of dataset `name` in `group`; kDataLoss when it is missing or unreadable.
p2p::Result<std::vector<hsize_t>> DatasetShape(hid_t group, const std::string& name);
// Reads all of dataset `name` as `memory_type` into `out` (sized by the caller from its shape).
p2p::Status ReadDataset(hid_t group, const std::string& name, hid_t memory_type, void* out);

// The HDF5 type of an info column's elements, in memory and in the file (`bool_type`: the
// enum that stores bool).
hid_t InfoColumnType(InfoColumn::Type type, hid_t bool_type);

}  // namespace pong::dataset::h5
