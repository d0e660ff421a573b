#pragma once

#include <filesystem>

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
HlocExportSummary export_map_for_hloc(const std::filesystem::path& map_path, const std::filesystem::path& out_dir,
                                      const HlocExportOptions& options, const std::filesystem::path& models_dir);

}  // namespace obscura
