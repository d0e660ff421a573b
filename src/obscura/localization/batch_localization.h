#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "obscura/geometry/rigid3d.h"
#include "obscura/io/query_list.h"
#include "obscura/localization/localization_result.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/localizer.h"
#include "obscura/localization/query_imports.h"

namespace obscura {

// The pose written for a query that is not localized. hloc writes the pose of the top
// retrieved reference so that a benchmark submission lists every query.
enum class FallbackPose { kNone, kTopReference };
// "none" | "top-reference"; throws naming `field` otherwise.
FallbackPose parse_fallback_pose(const std::string& name, const std::string& field = "fallback_pose");

struct BatchLocalizationOptions {
  std::filesystem::path images_dir;  // the listed names are paths below it
  LocalizeOptions localize;          // ransac.seed is mixed with each query's name
  FallbackPose fallback = FallbackPose::kNone;
  bool already_obfuscated = false;   // the images are already obfuscated with the map's scheme
  uint64_t seed = 0;                 // obfuscations with random colours
  int jobs = 1;
  QueryImportFiles imports;          // hloc features, matches, pairs, retrieval of the queries

  void check() const;
};

struct BatchQueryResult {
  std::string name;
  // Without the obfuscated image and the matches' pixels (a batch keeps every result:
  // ReferenceOutcome::matched_points is empty, the inliers stay). An image that cannot be
  // read or does not fit its camera is "not localized" with that reason.
  LocalizationResult result;
  std::optional<Rigid3d> written_pose;  // the pose, or with a fallback the top reference's
  std::string fallback_reference;       // the reference whose pose was written instead
};

// Called after each query with (done, total).
using BatchProgress = std::function<void(size_t done, size_t total)>;

// Fails naming the list line of a query whose image is missing (cheap: run it before
// loading the map).
void check_batch_queries(const std::vector<ListedQuery>& queries, const BatchLocalizationOptions& options);

// Localizes every listed query with one loaded map, `jobs` at a time; results in list
// order. check_batch_queries() runs first, and the imports are checked against the map
// (a query without imported features, features of another kind than the map's), so bad
// input stops it before any query is localized.
std::vector<BatchQueryResult> localize_batch(const Localizer& localizer, const std::vector<ListedQuery>& queries,
                                             const BatchLocalizationOptions& options,
                                             const BatchProgress& progress = {});

// results.txt (hloc's `name qw qx qy qz tx ty tz`, list order) of every written pose.
void write_batch_poses(const std::filesystem::path& file, const std::vector<BatchQueryResult>& results);

// {"queries", "localized", "fallback", "per_query": [{"name", "localized", "reason" |
//  "pose", "written_pose", "fallback_reference", ...localization_result_to_json}]}
nlohmann::json batch_results_to_json(const std::vector<BatchQueryResult>& results);

}  // namespace obscura
