#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "obscura/estimators/pose_estimate.h"
#include "obscura/estimators/ransac_options.h"
#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"

namespace obscura {

// One retrieved reference image and its matches with the query.
struct ReferenceView {
  Rigid3d cam_from_world;                          // known pose
  Camera camera;
  std::vector<Eigen::Vector2d> query_points;      // pixels in the query (COLMAP convention)
  std::vector<Eigen::Vector2d> reference_points;  // matching pixels in the reference
  std::vector<float> scores;                      // optional match confidences (PROSAC order)
};

// How a sample fixes the scale of the query's translation, which the five matches with
// reference A leave open.
enum class QueryScale {
  // From one match with another reference, drawn with the five (E5+1, the paper's sample).
  kSampled,
  // From every other reference's matches at once: the scale the most of them agree with
  // (scale_consensus.h). A sample then succeeds when its five matches are inliers,
  // whatever the inlier ratio of the other references.
  kConsensus,
};

// "sampled" | "consensus"; throws naming `field` otherwise.
QueryScale parse_query_scale(const std::string& name, const std::string& field = "scale");
std::string query_scale_name(QueryScale scale);

struct SemiGeneralizedPoseOptions {
  // ransac.max_error is the Sampson error in pixels (see estimate_semi_generalized_pose).
  RansacOptions ransac = default_ransac();
  // Fewer inliers (over all views) than this is a failure ("too few inliers").
  int min_inliers = 12;
  QueryScale scale = QueryScale::kConsensus;

  static RansacOptions default_ransac() {
    RansacOptions options;
    options.max_error = 4.0;
    return options;
  }
  void check() const;
};

// Query pose from matches with several posed reference images and no 3D points: E5+1
// samples (five matches with one reference, one with another) in LO-RANSAC. Every
// query-reference pair shares the one query pose, and all pairs' matches are scored by
// their Sampson error in pixels: the first-order distance of the match (query pixel,
// reference pixel) from the epipolar variety, with the gradient of x_qᵀ E x_r taken with
// respect to pixels, i.e. divided by each image's fx (x terms) and fy (y terms).
// Distortion is removed first. New best models and the result are refined over the
// inliers of all pairs by Levenberg-Marquardt (Cauchy loss, scale = max_error).
// Throws obscura::Error for inconsistent input sizes, invalid cameras or options;
// degenerate data (no view with 5 matches, a single view with matches, coinciding
// reference centres, non-finite values) give a failure with a reason.
PoseEstimate estimate_semi_generalized_pose(const Camera& query_camera, const std::vector<ReferenceView>& views,
                                            const SemiGeneralizedPoseOptions& options);

// Levenberg-Marquardt refinement of `initial` (Cauchy loss, scale = max_error_px) over the
// matches of `views` whose Sampson error at `initial` is below max_error_px, as the final
// step of E5+1 does; for refining a pose with other correspondences than those it was
// estimated from (segment centroids). Fewer than 6 such matches leave the pose as it is.
// The result's inliers are those below max_error_px at the refined pose.
PoseEstimate refine_semi_generalized_pose(const Camera& query_camera, const std::vector<ReferenceView>& views,
                                          const Rigid3d& initial, double max_error_px, int max_iterations = 50);

}  // namespace obscura
