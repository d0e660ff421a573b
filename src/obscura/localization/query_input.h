#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "obscura/features/features.h"
#include "obscura/geometry/camera.h"

namespace obscura {

struct QueryInput {
  std::string name;
  cv::Mat image;                  // the original photo, or with already_obfuscated the obfuscated image
  bool already_obfuscated = false;
  Camera camera;
  // The query's global descriptor computed by the client (on its original photo);
  // without it the localizer computes one when it can.
  std::optional<Eigen::VectorXf> global_descriptor;
  std::string exclude_reference;  // left out of retrieval (leave-one-out evaluation)
  uint64_t seed = 0;              // for obfuscations with random colours

  // Imported from another tool's files (localization/query_imports.h). The query's
  // features, which a map of imported features needs (Features::extractor: the import's
  // signature, ImportedFeatures::signature()).
  std::optional<Features> features;
  // The references to match, best first, instead of the map's retrieval (hloc pairs or
  // global descriptors); names the map does not hold are skipped.
  std::optional<std::vector<std::string>> shortlist;
  // Matches with the shortlisted references by name, used instead of matching
  // descriptors; a reference absent here is not matched.
  std::optional<std::map<std::string, std::vector<Match>>> matches;
};

}  // namespace obscura
