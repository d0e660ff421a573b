#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/features/features.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/map/map_config.h"

namespace obscura {

struct HlocExportOptions {
  int pairs_per_reference = 10;  // shortlist length per reference (hloc's num_matched)
  void check() const;
};

struct HlocExportSummary {
  int images = 0;
  int pairs = 0;    // lines of pairs.txt
  int matched = 0;  // groups of matches.h5 (a pair listed both ways is matched once)
};

// What hloc reads, from a map's stored features: OUT/features.h5 (float descriptors
// L2-normalised as hloc's matchers assume, `scales` and `oris`, the keypoints'
// `uncertainty` attribute), OUT/pairs.txt (each reference's shortlist by the map's
// retrieval, or the first others by name for a map without), OUT/matches.h5 (the map's
// matcher on those pairs). Each file is written atomically.
// Features and matches already computed, as an export writes them.
struct HlocExport {
  std::map<std::string, Features> features;      // by image name
  std::map<std::string, double> uncertainty;      // per image, hloc_keypoint_uncertainty
  std::vector<std::pair<std::string, std::string>> pairs;
  std::vector<HlocPairMatches> matches;           // each matched pair once
};

// hloc's keypoint uncertainty (its 1 px detection noise, in the image's own pixels) of
// features extracted with `config` from an image of `size`: the extractor's downscaling;
// 1 for imported features.
double hloc_keypoint_uncertainty(const FeatureConfig& config, cv::Size size);

// OUT/features.h5 (float descriptors L2-normalised as hloc's matchers assume, `scales`
// and `oris`, the `uncertainty` attribute), OUT/pairs.txt and OUT/matches.h5, each
// written atomically; OUT is created.
void write_hloc_export(const std::filesystem::path& out_dir, const HlocExport& data);

HlocExportSummary export_map_for_hloc(const std::filesystem::path& map_path, const std::filesystem::path& out_dir,
                                      const HlocExportOptions& options, const std::filesystem::path& models_dir);

}  // namespace obscura
