#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obscura/features/features.h"

namespace obscura {

// hloc's HDF5 files (Hierarchical-Localization, Sarlin et al.), so features, matches and
// global descriptors computed by learned models that cannot run here (SuperPoint,
// ALIKED, LightGlue, RoMa, MASt3R, NetVLAD, EigenPlaces) can be imported, and ours
// exported.
//
// features.h5: one group per image, named by its path relative to the image folder
// (a '/' in the name nests groups), holding
//   keypoints    N×2 float   pixel coordinates with the top-left pixel centre at (0, 0)
//   descriptors  D×N float   (uint8 for binary descriptors, an Obscura extension)
//   scores       N   float   (optional; "keypoint_scores" is read too)
//   image_size   2   integer (width, height; optional)
// Obscura's keypoints use COLMAP's convention (top-left pixel centre at (0.5, 0.5)), as
// hloc itself does when it adds 0.5 on import into COLMAP: importing adds 0.5, exporting
// subtracts it. Floats may be stored in half precision (hloc's as_half).
//
// matches.h5: one group per image pair holding
//   matches0          N0 integer  index into image 1's keypoints, -1 when unmatched
//   matching_scores0  N0 float    (optional)
// The group is "name0/name1" (nested; hloc since 2021) or "name0_name1" (older files),
// with '/' inside image names replaced by '-'; a pair stored the other way round is
// read and swapped.
//
// global descriptors (hloc's retrieval output): one group per image holding
//   global_descriptor  D float

// The file of an option value "hloc:FILE" (`option`, e.g. "--features", names it when
// FILE is missing); nothing for any other value.
std::optional<std::filesystem::path> hloc_file_option(const std::string& value, const std::string& option);

// Names of the images in a features file (every group holding "keypoints").
std::vector<std::string> list_hloc_features(const std::filesystem::path& file);

// Features of `image_name`; Features::extractor is `extractor_name`. Errors name the file,
// the dataset and what was expected (missing group, wrong shape, non-numeric data).
Features read_hloc_features(const std::filesystem::path& file, const std::string& image_name,
                            const std::string& extractor_name = "hloc");

// What an export for hloc adds to the plain layout.
struct HlocFeatureWriteOptions {
  // L2-normalise float descriptors: hloc's matchers (NN-ratio, NN-mutual) compare
  // descriptors by dot product and assume unit vectors, which SIFT's are not.
  bool normalize_descriptors = false;
  // Also "scales" (Keypoint::scale, the described neighbourhood's diameter in pixels) and
  // "oris" (radians), as hloc's SIFT writes them.
  bool keypoint_geometry = false;
  // Per image: the "uncertainty" attribute of "keypoints" (detection noise in the image's
  // own pixels, hloc's 1 px times the extractor's downscaling). Images not listed get none.
  std::map<std::string, double> uncertainty;
};

// Writes one group per entry (atomically: the old file stays until the new one is
// complete).
void write_hloc_features(const std::filesystem::path& file,
                         const std::map<std::string, Features>& features,
                         const HlocFeatureWriteOptions& options = {});

enum class HlocPairNaming { kNested, kUnderscore };

struct HlocPairMatches {
  std::string name0, name1;
  size_t num_keypoints0 = 0;  // length of matches0
  std::vector<Match> matches;  // query = image 0, reference = image 1
};

// The matches of image pair (name0, name1), query = name0. With the keypoint counts
// given, indices out of range and a matches0 of the wrong length are errors.
std::vector<Match> read_hloc_matches(const std::filesystem::path& file, const std::string& name0,
                                     const std::string& name1,
                                     std::optional<size_t> num_keypoints0 = std::nullopt,
                                     std::optional<size_t> num_keypoints1 = std::nullopt);

// The same, or nothing when the file holds no group for the pair in any naming or order
// (hloc's matcher skips pairs; such a pair is "not matched").
std::optional<std::vector<Match>> find_hloc_matches(const std::filesystem::path& file, const std::string& name0,
                                                    const std::string& name1,
                                                    std::optional<size_t> num_keypoints0 = std::nullopt,
                                                    std::optional<size_t> num_keypoints1 = std::nullopt);

// The pair group name hloc uses.
std::string hloc_pair_name(const std::string& name0, const std::string& name1,
                           HlocPairNaming naming = HlocPairNaming::kNested);

void write_hloc_matches(const std::filesystem::path& file, const std::vector<HlocPairMatches>& pairs,
                        HlocPairNaming naming = HlocPairNaming::kNested);

// Every image's global descriptor (groups holding "global_descriptor").
std::map<std::string, Eigen::VectorXf> read_hloc_global_descriptors(const std::filesystem::path& file);
void write_hloc_global_descriptors(const std::filesystem::path& file,
                                   const std::map<std::string, Eigen::VectorXf>& descriptors);

}  // namespace obscura
