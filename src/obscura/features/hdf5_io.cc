#include "obscura/features/hdf5_io.h"

#include <algorithm>
#include <cmath>

namespace obscura::hdf5 {
namespace fs = std::filesystem;

// The HDF5 library is not built thread-safe on every system: all calls go through one
// lock. Its default error printing is switched off (the library never prints; failures
// become obscura::Error).
std::unique_lock<std::mutex> lock_hdf5() {
  static std::mutex mutex;
  static std::once_flag quiet;
  std::call_once(quiet, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
  return std::unique_lock<std::mutex>(mutex);
}

Handle open_for_reading(const fs::path& file) {
  if (!fs::is_regular_file(file)) fail("{}: no such file", file.string());
  Handle handle(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!handle.valid()) fail("{}: not a readable HDF5 file", file.string());
  return handle;
}

// True when every component of `path` exists below `location` (H5Lexists on a nested
// path fails when a parent is missing).
bool path_exists(hid_t location, const std::string& path) {
  size_t end = 0;
  while (end != std::string::npos) {
    end = path.find('/', end + 1);
    const std::string prefix = path.substr(0, end);
    if (H5Lexists(location, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}


// Shape and class of dataset `name` in `group`; `where` names it in errors.
NumericDataset inspect(hid_t dataset, const std::string& where) {
  Handle type(H5Dget_type(dataset), H5Tclose);
  const H5T_class_t type_class = H5Tget_class(type.get());
  if (type_class != H5T_FLOAT && type_class != H5T_INTEGER) {
    fail("{}: expected numeric data, found another HDF5 type class", where);
  }
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail("{}: cannot read the dataset's shape", where);
  NumericDataset info;
  info.integer = type_class == H5T_INTEGER;
  info.dims.resize(rank);
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), info.dims.data(), nullptr);
  hsize_t count = 1;
  for (const hsize_t d : info.dims) {
    if (d != 0 && count > kMaxDatasetValues / d) {
      fail("{}: shape {} holds more than {} values (the most a dataset may hold here)", where,
           shape_string(info.dims), kMaxDatasetValues);
    }
    count *= d;
  }
  info.count = static_cast<size_t>(count);
  const Handle creation(H5Dget_create_plist(dataset), H5Pclose);
  const hsize_t declared = count * H5Tget_size(type.get());
  if (count > 0 && creation.valid() && H5Pget_nfilters(creation.get()) == 0) {
    const hsize_t stored = H5Dget_storage_size(dataset);
    if (stored < declared) {
      fail("{}: shape {} declares {} bytes but the file stores {} of them (unwritten data)", where,
           shape_string(info.dims), declared, stored);
    }
  }
  return info;
}

std::string shape_string(const std::vector<hsize_t>& dims) {
  std::string s = "(";
  for (size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + (dims.size() == 1 ? ",)" : ")");
}

std::vector<float> read_floats(hid_t group, const std::string& name, const std::string& where,
                               NumericDataset& info) {
  std::vector<float> values = read_values<float>(group, name, where, H5T_NATIVE_FLOAT, info);
  for (float v : values) {
    if (!std::isfinite(v)) fail("{}: holds a value that is not finite", where);
  }
  return values;
}

Handle create_file(const fs::path& file) {
  Handle handle(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!handle.valid()) fail("{}: cannot create an HDF5 file there", file.string());
  return handle;
}

// Creates dataset `path` (parents created as needed) holding `data`.
void write_dataset(hid_t file, const std::string& path, hid_t file_type, hid_t memory_type,
                   const std::vector<hsize_t>& dims, const void* data, const fs::path& where) {
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle dataset(H5Dcreate2(file, path.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT,
                            H5P_DEFAULT),
                 H5Dclose);
  if (!dataset.valid()) fail("{}: cannot create dataset /{}", where.string(), path);
  bool empty = false;
  for (hsize_t d : dims) empty |= d == 0;
  if (!empty && H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    fail("{}: cannot write dataset /{}", where.string(), path);
  }
}

// A scalar double attribute `name` on the object at `path`.
void write_double_attribute(hid_t file, const std::string& path, const char* name, double value,
                            const fs::path& where) {
  Handle object(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attribute(H5Acreate2(object.get(), name, H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!object.valid() || !attribute.valid() || H5Awrite(attribute.get(), H5T_NATIVE_DOUBLE, &value) < 0) {
    fail("{}: cannot write attribute {} of /{}", where.string(), name, path);
  }
}

// Paths of the groups (below the root) that hold a dataset called `dataset_name`.
std::vector<std::string> groups_holding(hid_t file, const std::string& dataset_name) {
  struct Search {
    std::string suffix;
    std::vector<std::string> found;
  } search{"/" + dataset_name, {}};
  const auto visit = [](hid_t root, const char* name, const H5L_info_t* info, void* data) -> herr_t {
    auto* s = static_cast<Search*>(data);
    if (info->type != H5L_TYPE_HARD) return 0;
    const std::string path = name;
    if (path.size() <= s->suffix.size() ||
        path.compare(path.size() - s->suffix.size(), s->suffix.size(), s->suffix) != 0) {
      return 0;
    }
    Handle object(H5Oopen(root, name, H5P_DEFAULT), H5Oclose);
    if (object.valid() && H5Iget_type(object.get()) == H5I_DATASET) {
      s->found.push_back(path.substr(0, path.size() - s->suffix.size()));
    }
    return 0;
  };
  H5Lvisit(file, H5_INDEX_NAME, H5_ITER_INC, visit, &search);
  std::sort(search.found.begin(), search.found.end());
  return search.found;
}

}  // namespace obscura::hdf5
