#include "obscura/features/hloc_h5.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "obscura/features/hdf5_io.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;
using namespace hdf5;
namespace {

std::string flatten_name(const std::string& name) {
  std::string flat = name;
  std::replace(flat.begin(), flat.end(), '/', '-');
  return flat;
}

}  // namespace

std::optional<fs::path> hloc_file_option(const std::string& value, const std::string& option) {
  if (value.rfind("hloc:", 0) != 0) return std::nullopt;
  if (value.size() == 5) fail("{} hloc:FILE: the file is missing", option);
  return fs::path(value.substr(5));
}

std::vector<std::string> list_hloc_features(const fs::path& file) {
  auto lock = lock_hdf5();
  const Handle handle = open_for_reading(file);
  return groups_holding(handle.get(), "keypoints");
}

Features read_hloc_features(const fs::path& file, const std::string& image_name,
                            const std::string& extractor_name) {
  auto lock = lock_hdf5();
  const Handle handle = open_for_reading(file);
  const std::string where = file.string() + ":/" + image_name;
  if (!path_exists(handle.get(), image_name)) fail("{}: no such image group", where);
  const Handle group(H5Gopen2(handle.get(), image_name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.valid()) fail("{}: not a group", where);
  if (H5Lexists(group.get(), "keypoints", H5P_DEFAULT) <= 0) {
    fail("{}: missing dataset 'keypoints'", where);
  }

  NumericDataset info;
  const std::vector<float> xy = read_floats(group.get(), "keypoints", where + "/keypoints", info);
  if (info.dims.size() != 2 || info.dims[1] != 2) {
    fail("{}/keypoints: shape {}, expected (N, 2)", where, shape_string(info.dims));
  }
  const size_t n = info.dims[0];
  Features features;
  features.extractor = extractor_name;
  features.keypoints.resize(n);
  for (size_t i = 0; i < n; ++i) {
    // hloc's origin is the top-left pixel's centre; COLMAP's is that pixel's corner.
    features.keypoints[i].x = xy[2 * i] + 0.5f;
    features.keypoints[i].y = xy[2 * i + 1] + 0.5f;
  }

  // hloc's extractors write "scores"; LightGlue-era exporters "keypoint_scores".
  for (const char* scores_name : {"scores", "keypoint_scores"}) {
    if (H5Lexists(group.get(), scores_name, H5P_DEFAULT) <= 0) continue;
    const std::string swhere = where + "/" + scores_name;
    const std::vector<float> scores = read_floats(group.get(), scores_name, swhere, info);
    if (info.dims.size() != 1 || info.dims[0] != n) {
      fail("{}: shape {}, expected ({},)", swhere, shape_string(info.dims), n);
    }
    for (size_t i = 0; i < n; ++i) features.keypoints[i].score = scores[i];
    break;
  }

  if (H5Lexists(group.get(), "descriptors", H5P_DEFAULT) > 0) {
    const std::string dwhere = where + "/descriptors";
    Handle dataset(H5Dopen2(group.get(), "descriptors", H5P_DEFAULT), H5Dclose);
    if (!dataset.valid()) fail("{}: cannot open the dataset", dwhere);
    info = inspect(dataset.get(), dwhere);
    if (info.dims.size() != 2 || info.dims[1] != n || info.dims[0] == 0) {
      fail("{}: shape {}, expected (D, {}) (descriptors are stored one per column){}", dwhere,
           shape_string(info.dims), n,
           info.dims.size() == 2 && info.dims[0] == n ? "; the file stores them transposed" : "");
    }
    const int dim = static_cast<int>(info.dims[0]);
    Handle type(H5Dget_type(dataset.get()), H5Tclose);
    const bool binary = info.integer && H5Tget_size(type.get()) == 1 &&
                        H5Tget_sign(type.get()) == H5T_SGN_NONE;
    cv::Mat stored(dim, static_cast<int>(n), binary ? CV_8U : CV_32F);
    if (n > 0 && H5Dread(dataset.get(), binary ? H5T_NATIVE_UCHAR : H5T_NATIVE_FLOAT, H5S_ALL,
                         H5S_ALL, H5P_DEFAULT, stored.data) < 0) {
      fail("{}: cannot read the data", dwhere);
    }
    if (!binary && n > 0 && !cv::checkRange(stored)) {
      fail("{}: holds a value that is not finite", dwhere);
    }
    if (n > 0) features.descriptors = stored.t();
    else features.descriptors.create(0, dim, stored.type());
    features.descriptor_kind = binary ? DescriptorKind::kBinary : DescriptorKind::kFloat;
  }

  if (H5Lexists(group.get(), "image_size", H5P_DEFAULT) > 0) {
    const std::vector<int64_t> size = read_values<int64_t>(
        group.get(), "image_size", where + "/image_size", H5T_NATIVE_INT64, info);
    if (info.dims.size() != 1 || info.dims[0] != 2 || size[0] <= 0 || size[1] <= 0) {
      fail("{}/image_size: expected two positive values (width, height)", where);
    }
    features.image_size = cv::Size(static_cast<int>(size[0]), static_cast<int>(size[1]));
  }
  return features;
}

void write_hloc_features(const fs::path& file, const std::map<std::string, Features>& features,
                         const HlocFeatureWriteOptions& options) {
  for (const auto& [name, f] : features) f.check(file.string() + ":/" + name);
  write_h5_atomic(file, [&](hid_t h5, const fs::path& where) {
    for (const auto& [name, f] : features) {
      const hsize_t n = f.keypoints.size();
      std::vector<float> xy(2 * n), scores(n);
      for (size_t i = 0; i < n; ++i) {
        xy[2 * i] = f.keypoints[i].x - 0.5f;
        xy[2 * i + 1] = f.keypoints[i].y - 0.5f;
        scores[i] = f.keypoints[i].score;
      }
      write_dataset(h5, name + "/keypoints", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {n, 2}, xy.data(), where);
      write_dataset(h5, name + "/scores", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {n}, scores.data(), where);
      if (const auto it = options.uncertainty.find(name); it != options.uncertainty.end()) {
        write_double_attribute(h5, name + "/keypoints", "uncertainty", it->second, where);
      }
      if (options.keypoint_geometry) {
        std::vector<float> scales(n), oris(n);
        for (size_t i = 0; i < n; ++i) {
          scales[i] = f.keypoints[i].scale;
          oris[i] = f.keypoints[i].orientation;
        }
        write_dataset(h5, name + "/scales", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {n}, scales.data(), where);
        write_dataset(h5, name + "/oris", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {n}, oris.data(), where);
      }
      if (f.descriptors.cols > 0) {
        // hloc keeps SIFT as float32, so byte (SIFT) descriptors are written as floats.
        cv::Mat rows = f.descriptors;
        if (f.descriptor_kind == DescriptorKind::kUint8) f.descriptors.convertTo(rows, CV_32F);
        if (options.normalize_descriptors && !f.binary() && n > 0) {
          if (rows.data == f.descriptors.data) rows = f.descriptors.clone();
          for (int i = 0; i < rows.rows; ++i) {
            const double norm = cv::norm(rows.row(i));
            if (norm > 0) rows.row(i) /= norm;
          }
        }
        const cv::Mat columns = n > 0 ? cv::Mat(rows.t()) : cv::Mat();  // D×N
        const hsize_t dim = static_cast<hsize_t>(f.descriptors.cols);
        if (f.binary()) {
          write_dataset(h5, name + "/descriptors", H5T_STD_U8LE, H5T_NATIVE_UCHAR, {dim, n},
                        columns.data, where);
        } else {
          write_dataset(h5, name + "/descriptors", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {dim, n},
                        columns.data, where);
        }
      }
      if (f.image_size.width > 0 && f.image_size.height > 0) {
        const int64_t size[2] = {f.image_size.width, f.image_size.height};
        write_dataset(h5, name + "/image_size", H5T_STD_I64LE, H5T_NATIVE_INT64, {2}, size, where);
      }
    }
  });
}

std::string hloc_pair_name(const std::string& name0, const std::string& name1,
                           HlocPairNaming naming) {
  return flatten_name(name0) + (naming == HlocPairNaming::kNested ? "/" : "_") + flatten_name(name1);
}

std::vector<Match> read_hloc_matches(const fs::path& file, const std::string& name0,
                                     const std::string& name1, std::optional<size_t> num_keypoints0,
                                     std::optional<size_t> num_keypoints1) {
  std::optional<std::vector<Match>> matches = find_hloc_matches(file, name0, name1, num_keypoints0, num_keypoints1);
  if (!matches) {
    fail("{}: no matches for pair ({}, {}) (looked for groups {} and {}, either order)", file.string(), name0, name1,
         hloc_pair_name(name0, name1), hloc_pair_name(name0, name1, HlocPairNaming::kUnderscore));
  }
  return std::move(*matches);
}

std::optional<std::vector<Match>> find_hloc_matches(const fs::path& file, const std::string& name0,
                                                    const std::string& name1, std::optional<size_t> num_keypoints0,
                                                    std::optional<size_t> num_keypoints1) {
  auto lock = lock_hdf5();
  const Handle handle = open_for_reading(file);
  // hloc's own lookup order: nested, nested reversed, old, old reversed.
  std::string pair;
  bool reversed = false;
  for (const auto& [naming, swap] : {std::pair{HlocPairNaming::kNested, false},
                                     std::pair{HlocPairNaming::kNested, true},
                                     std::pair{HlocPairNaming::kUnderscore, false},
                                     std::pair{HlocPairNaming::kUnderscore, true}}) {
    const std::string candidate = swap ? hloc_pair_name(name1, name0, naming)
                                       : hloc_pair_name(name0, name1, naming);
    if (path_exists(handle.get(), candidate)) {
      pair = candidate;
      reversed = swap;
      break;
    }
  }
  if (pair.empty()) return std::nullopt;
  const std::string where = file.string() + ":/" + pair;
  const Handle group(H5Gopen2(handle.get(), pair.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.valid()) fail("{}: not a group", where);
  if (H5Lexists(group.get(), "matches0", H5P_DEFAULT) <= 0) fail("{}: missing dataset 'matches0'", where);

  NumericDataset info;
  const std::vector<int64_t> indices =
      read_values<int64_t>(group.get(), "matches0", where + "/matches0", H5T_NATIVE_INT64, info);
  if (!info.integer) fail("{}/matches0: expected integers, found floating-point data", where);
  if (info.dims.size() != 1) {
    fail("{}/matches0: shape {}, expected (N0,)", where, shape_string(info.dims));
  }
  // Sizes as stored: image 0 of the group is name1 when the pair is reversed.
  const std::optional<size_t> stored0 = reversed ? num_keypoints1 : num_keypoints0;
  const std::optional<size_t> stored1 = reversed ? num_keypoints0 : num_keypoints1;
  if (stored0 && indices.size() != *stored0) {
    fail("{}/matches0: {} entries, expected one per keypoint of {} ({})", where, indices.size(),
         reversed ? name1 : name0, *stored0);
  }
  std::vector<float> scores(indices.size(), 1.0f);
  if (H5Lexists(group.get(), "matching_scores0", H5P_DEFAULT) > 0) {
    scores = read_floats(group.get(), "matching_scores0", where + "/matching_scores0", info);
    if (info.dims.size() != 1 || scores.size() != indices.size()) {
      fail("{}/matching_scores0: shape {}, expected ({},) like matches0", where,
           shape_string(info.dims), indices.size());
    }
  }

  std::vector<Match> matches;
  for (size_t i = 0; i < indices.size(); ++i) {
    const int64_t j = indices[i];
    if (j == -1) continue;
    if (j < -1 || (stored1 && j >= static_cast<int64_t>(*stored1)) || j > INT32_MAX) {
      fail("{}/matches0: entry {} is {}, expected -1 or a keypoint index 0..{}", where, i, j,
           stored1 ? std::to_string(static_cast<int64_t>(*stored1) - 1) : std::string("2^31"));
    }
    Match m{static_cast<int>(i), static_cast<int>(j), scores[i]};
    if (reversed) std::swap(m.query, m.reference);
    matches.push_back(m);
  }
  if (reversed) {
    std::sort(matches.begin(), matches.end(),
              [](const Match& a, const Match& b) { return a.query < b.query; });
  }
  return matches;
}

void write_hloc_matches(const fs::path& file, const std::vector<HlocPairMatches>& pairs,
                        HlocPairNaming naming) {
  for (const HlocPairMatches& p : pairs) {
    for (const Match& m : p.matches) {
      if (m.query < 0 || static_cast<size_t>(m.query) >= p.num_keypoints0 || m.reference < 0) {
        fail("{}: pair ({}, {}) has match {}→{} outside the {} keypoints of {}", file.string(),
             p.name0, p.name1, m.query, m.reference, p.num_keypoints0, p.name0);
      }
    }
  }
  write_h5_atomic(file, [&](hid_t h5, const fs::path& where) {
    for (const HlocPairMatches& p : pairs) {
      std::vector<int32_t> matches0(p.num_keypoints0, -1);
      std::vector<float> scores0(p.num_keypoints0, 0.0f);
      for (const Match& m : p.matches) {
        if (matches0[m.query] != -1) {
          fail("{}: pair ({}, {}) matches keypoint {} of {} twice, which matches0 cannot hold",
               file.string(), p.name0, p.name1, m.query, p.name0);
        }
        matches0[m.query] = m.reference;
        scores0[m.query] = m.confidence;
      }
      const std::string pair = hloc_pair_name(p.name0, p.name1, naming);
      const hsize_t n = p.num_keypoints0;
      write_dataset(h5, pair + "/matches0", H5T_STD_I32LE, H5T_NATIVE_INT32, {n}, matches0.data(), where);
      write_dataset(h5, pair + "/matching_scores0", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {n},
                    scores0.data(), where);
    }
  });
}

std::map<std::string, Eigen::VectorXf> read_hloc_global_descriptors(const fs::path& file) {
  auto lock = lock_hdf5();
  const Handle handle = open_for_reading(file);
  std::map<std::string, Eigen::VectorXf> result;
  for (const std::string& name : groups_holding(handle.get(), "global_descriptor")) {
    const std::string where = file.string() + ":/" + name + "/global_descriptor";
    NumericDataset info;
    const Handle group(H5Gopen2(handle.get(), name.c_str(), H5P_DEFAULT), H5Gclose);
    const std::vector<float> values = read_floats(group.get(), "global_descriptor", where, info);
    // hloc writes (D,); some exporters keep a leading batch axis (1, D).
    const bool vector_shape = info.dims.size() == 1 || (info.dims.size() == 2 && info.dims[0] == 1);
    if (!vector_shape || values.empty()) {
      fail("{}: shape {}, expected (D,)", where, shape_string(info.dims));
    }
    if (!result.empty() && static_cast<size_t>(result.begin()->second.size()) != values.size()) {
      fail("{}: {} dimensions, but {} has {}", where, values.size(), result.begin()->first,
           result.begin()->second.size());
    }
    result[name] = Eigen::Map<const Eigen::VectorXf>(values.data(), static_cast<Eigen::Index>(values.size()));
  }
  if (result.empty()) fail("{}: no group holds a 'global_descriptor' dataset", file.string());
  return result;
}

void write_hloc_global_descriptors(const fs::path& file,
                                   const std::map<std::string, Eigen::VectorXf>& descriptors) {
  write_h5_atomic(file, [&](hid_t h5, const fs::path& where) {
    for (const auto& [name, d] : descriptors) {
      const hsize_t dim = static_cast<hsize_t>(d.size());
      write_dataset(h5, name + "/global_descriptor", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {dim},
                    d.data(), where);
    }
  });
}

}  // namespace obscura
