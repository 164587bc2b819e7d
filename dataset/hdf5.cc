#include "dataset/hdf5.h"

#include <algorithm>
#include <utility>

namespace pong::dataset::h5 {
namespace {

p2p::Status WriteScalarAttribute(hid_t object, const std::string& name, hid_t type,
                                 const void* value) {
  if (H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attribute(H5Acreate2(object, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                   H5Aclose);
  if (!attribute.valid() || H5Awrite(attribute.get(), type, value) < 0) {
    return p2p::DataLoss("cannot write attribute '" + name + "'");
  }
  return p2p::Status::Ok();
}

p2p::Result<Handle> OpenAttribute(hid_t object, const std::string& name) {
  if (H5Aexists(object, name.c_str()) <= 0)
    return p2p::DataLoss("attribute '" + name + "' is missing");
  Handle attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!attribute.valid()) return p2p::DataLoss("attribute '" + name + "' is unreadable");
  return attribute;
}

template <typename T>
p2p::Result<T> ReadScalarAttribute(hid_t object, const std::string& name, hid_t memory_type) {
  auto attribute = OpenAttribute(object, name);
  if (!attribute.ok()) return attribute.status();
  Handle type(H5Aget_type(attribute->get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_INTEGER && H5Tget_class(type.get()) != H5T_FLOAT) {
    return p2p::DataLoss("attribute '" + name + "' is not a number");
  }
  T value{};
  if (H5Aread(attribute->get(), memory_type, &value) < 0) {
    return p2p::DataLoss("attribute '" + name + "' is unreadable");
  }
  return value;
}

}  // namespace

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    Reset();
    id_ = std::exchange(other.id_, -1);
    close_ = other.close_;
  }
  return *this;
}

void Handle::Reset() {
  if (id_ >= 0 && close_ != nullptr) close_(id_);
  id_ = -1;
}

std::mutex& LibraryMutex() {
  static std::mutex mutex;
  return mutex;
}

void Quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

Handle BoolType() {
  Handle type(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose);
  const int8_t no = 0;
  const int8_t yes = 1;
  H5Tenum_insert(type.get(), "FALSE", &no);
  H5Tenum_insert(type.get(), "TRUE", &yes);
  return type;
}

p2p::Status WriteAttribute(hid_t object, const std::string& name, int64_t value) {
  return WriteScalarAttribute(object, name, H5T_NATIVE_INT64, &value);
}
p2p::Status WriteAttribute(hid_t object, const std::string& name, uint64_t value) {
  return WriteScalarAttribute(object, name, H5T_NATIVE_UINT64, &value);
}
p2p::Status WriteAttribute(hid_t object, const std::string& name, double value) {
  return WriteScalarAttribute(object, name, H5T_NATIVE_DOUBLE, &value);
}

p2p::Status WriteAttribute(hid_t object, const std::string& name, const std::string& value) {
  // A variable-length UTF-8 string, which h5py reads as str.
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const char* text = value.c_str();
  return WriteScalarAttribute(object, name, type.get(), &text);
}

bool HasAttribute(hid_t object, const std::string& name) {
  return H5Aexists(object, name.c_str()) > 0;
}

p2p::Result<int64_t> ReadIntAttribute(hid_t object, const std::string& name) {
  return ReadScalarAttribute<int64_t>(object, name, H5T_NATIVE_INT64);
}

p2p::Result<uint64_t> ReadUintAttribute(hid_t object, const std::string& name) {
  return ReadScalarAttribute<uint64_t>(object, name, H5T_NATIVE_UINT64);
}

p2p::Result<std::string> ReadStringAttribute(hid_t object, const std::string& name) {
  auto attribute = OpenAttribute(object, name);
  if (!attribute.ok()) return attribute.status();
  Handle file_type(H5Aget_type(attribute->get()), H5Tclose);
  if (H5Tget_class(file_type.get()) != H5T_STRING) {
    return p2p::DataLoss("attribute '" + name + "' is not a string");
  }
  if (H5Tis_variable_str(file_type.get()) > 0) {
    Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5Tget_cset(file_type.get()));
    char* text = nullptr;
    if (H5Aread(attribute->get(), type.get(), &text) < 0 || text == nullptr) {
      return p2p::DataLoss("attribute '" + name + "' is unreadable");
    }
    std::string value(text);
    H5free_memory(text);
    return value;
  }
  const size_t size = H5Tget_size(file_type.get());
  std::string value(size, '\0');
  if (H5Aread(attribute->get(), file_type.get(), value.data()) < 0) {
    return p2p::DataLoss("attribute '" + name + "' is unreadable");
  }
  value.resize(std::min(value.size(), value.find('\0')));
  return value;
}

p2p::Status WriteDataset(hid_t group, const std::string& name, hid_t type, size_t rows,
                         std::span<const hsize_t> row_shape, size_t chunk_rows, int gzip_level,
                         const void* data) {
  std::vector<hsize_t> dims{rows};
  dims.insert(dims.end(), row_shape.begin(), row_shape.end());
  std::vector<hsize_t> max_dims = dims;
  max_dims[0] = H5S_UNLIMITED;
  std::vector<hsize_t> chunk = dims;
  chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(rows, chunk_rows));
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()),
               H5Sclose);
  Handle properties(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(properties.get(), static_cast<int>(chunk.size()), chunk.data());
  if (gzip_level > 0) H5Pset_deflate(properties.get(), static_cast<unsigned>(gzip_level));
  Handle dataset(H5Dcreate2(group, name.c_str(), type, space.get(), H5P_DEFAULT, properties.get(),
                            H5P_DEFAULT),
                 H5Dclose);
  if (!dataset.valid()) return p2p::DataLoss("cannot create dataset '" + name + "'");
  if (rows > 0 && H5Dwrite(dataset.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    return p2p::DataLoss("cannot write dataset '" + name + "'");
  }
  return p2p::Status::Ok();
}

p2p::Result<Handle> OpenOrCreateGroups(hid_t parent, const std::string& path) {
  Handle group(H5Oopen(parent, ".", H5P_DEFAULT), H5Oclose);
  size_t begin = 0;
  while (begin < path.size()) {
    size_t end = path.find('/', begin);
    if (end == std::string::npos) end = path.size();
    const std::string name = path.substr(begin, end - begin);
    begin = end + 1;
    if (name.empty()) continue;
    const hid_t at = group.get();
    if (H5Lexists(at, name.c_str(), H5P_DEFAULT) > 0) {
      group = Handle(H5Gopen2(at, name.c_str(), H5P_DEFAULT), H5Gclose);
    } else {
      group = Handle(H5Gcreate2(at, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    }
    if (!group.valid()) return p2p::DataLoss("cannot open or create group '" + path + "'");
  }
  return group;
}

p2p::Result<std::vector<hsize_t>> DatasetShape(hid_t group, const std::string& name) {
  if (H5Lexists(group, name.c_str(), H5P_DEFAULT) <= 0) {
    return p2p::DataLoss("dataset '" + name + "' is missing");
  }
  Handle dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.valid()) return p2p::DataLoss("dataset '" + name + "' is unreadable");
  Handle space(H5Dget_space(dataset.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) return p2p::DataLoss("dataset '" + name + "' has no readable shape");
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

p2p::Status ReadDataset(hid_t group, const std::string& name, hid_t memory_type, void* out) {
  Handle dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.valid()) return p2p::DataLoss("dataset '" + name + "' is unreadable");
  if (H5Dread(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    return p2p::DataLoss("dataset '" + name + "' does not read (truncated or corrupt data)");
  }
  return p2p::Status::Ok();
}

hid_t InfoColumnType(InfoColumn::Type type, hid_t bool_type) {
  switch (type) {
    case InfoColumn::Type::kInt8:
      return H5T_NATIVE_INT8;
    case InfoColumn::Type::kUint8:
      return H5T_NATIVE_UINT8;
    case InfoColumn::Type::kInt32:
      return H5T_NATIVE_INT32;
    case InfoColumn::Type::kInt64:
      return H5T_NATIVE_INT64;
    case InfoColumn::Type::kFloat32:
      return H5T_NATIVE_FLOAT;
    case InfoColumn::Type::kFloat64:
      return H5T_NATIVE_DOUBLE;
    case InfoColumn::Type::kBool:
      return bool_type;
  }
  return H5T_NATIVE_DOUBLE;
}

}  // namespace pong::dataset::h5
