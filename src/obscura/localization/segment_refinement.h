#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "obscura/features/features.h"
#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/candidates.h"
#include "obscura/localization/localization_result.h"
#include "obscura/localization/pose_hypothesis.h"
#include "obscura/map/loaded_map.h"

namespace obscura {

struct RefinedPose {
  Rigid3d cam_from_world;  // the pose given when the refinement did not run
  RefinementReport report;
};

// Refines `pose` on matches between the centroids of corresponding query and reference
// segments (segment_matching.h), with RefinementOptions::method kSegmentsAndFeatures also
// on the pose's inlier feature matches (one InlierMatches per candidate). Runs only when
// the query has labels and some reference shares segments with it.
RefinedPose refine_with_segments(const LoadedMap& map, const Camera& query_camera, const cv::Mat& query_labels,
                                 const Features& query, const std::vector<Candidate>& candidates,
                                 const std::vector<InlierMatches>& inlier_matches, const Rigid3d& pose,
                                 const RefinementOptions& options);

}  // namespace obscura
