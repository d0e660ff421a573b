#pragma once

// Thin wrappers over the HDF5 C library for the hloc file readers and writers: one lock
// for every call (the library is not thread-safe everywhere), owned identifiers, checked
// reads whose errors name the dataset, and atomic writes.

#include <filesystem>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

#include <hdf5.h>

#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura::hdf5 {

// The HDF5 library is not built thread-safe on every system: all calls go through one
// lock. Its default error printing is switched off (the library never prints; failures
// become obscura::Error).
std::unique_lock<std::mutex> lock_hdf5();

// Owns an HDF5 identifier.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

Handle open_for_reading(const std::filesystem::path& file);

// True when every component of `path` exists below `location` (H5Lexists on a nested
// path fails when a parent is missing).
bool path_exists(hid_t location, const std::string& path);

// The shape of a numeric dataset, and whether it holds integers.
struct NumericDataset {
  std::vector<hsize_t> dims;
  bool integer = false;
  size_t count = 0;  // values: the product of dims
};

// A dataset is read whole into memory, so its shape is bounded (2^28 values: 1 GiB of
// float32, far above any hloc file's features, matches or global descriptors).
constexpr hsize_t kMaxDatasetValues = hsize_t{1} << 28;

// Shape and class of `dataset`; `where` names it in errors. Refuses shapes whose product
// overflows or exceeds kMaxDatasetValues, and an uncompressed dataset that stores fewer
// bytes than its shape declares: HDF5 reads unwritten data as fill values, so a few
// kilobytes of file could otherwise make a reader allocate and fill gigabytes.
NumericDataset inspect(hid_t dataset, const std::string& where);

std::string shape_string(const std::vector<hsize_t>& dims);

template <typename T>
std::vector<T> read_values(hid_t group, const std::string& name, const std::string& where,
                           hid_t memory_type, NumericDataset& info) {
  Handle dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.valid()) fail("{}: cannot open the dataset", where);
  info = inspect(dataset.get(), where);
  std::vector<T> values(info.count);
  if (!values.empty() &&
      H5Dread(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
    fail("{}: cannot read the data (not convertible to {})", where,
         memory_type == H5T_NATIVE_FLOAT ? "float" : "integers");
  }
  return values;
}

std::vector<float> read_floats(hid_t group, const std::string& name, const std::string& where,
                               NumericDataset& info);

Handle create_file(const std::filesystem::path& file);

// Creates dataset `path` (parents created as needed) holding `data`.
void write_dataset(hid_t file, const std::string& path, hid_t file_type, hid_t memory_type,
                   const std::vector<hsize_t>& dims, const void* data, const std::filesystem::path& where);

// A scalar double attribute `name` on the object at `path`.
void write_double_attribute(hid_t file, const std::string& path, const char* name, double value,
                            const std::filesystem::path& where);

// Writes an HDF5 file through `fill` so that `file` is replaced only once complete.
template <typename Fill>
void write_h5_atomic(const std::filesystem::path& file, Fill fill) {
  const std::filesystem::path temporary = temporary_sibling(file);
  try {
    {
      auto lock = lock_hdf5();
      const Handle handle = create_file(temporary);
      fill(handle.get(), temporary);
      if (H5Fflush(handle.get(), H5F_SCOPE_GLOBAL) < 0) fail("{}: cannot flush", temporary.string());
    }
    commit_atomic(temporary, file);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
}

// Paths of the groups (below the root) that hold a dataset called `dataset_name`.
std::vector<std::string> groups_holding(hid_t file, const std::string& dataset_name);

}  // namespace obscura::hdf5
