#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "obscura/estimators/ransac_options.h"
#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"

namespace obscura {

struct RelativePoseOptions {
  // ransac.max_error is the Sampson error in pixels, as for the semi-generalized pose.
  RansacOptions ransac = default_ransac();
  // Fewer inliers than this is a failure ("too few inliers").
  int min_inliers = 15;

  static RansacOptions default_ransac() {
    RansacOptions options;
    options.max_error = 2.0;
    return options;
  }
  void check() const;
};

struct RelativePoseEstimate {
  bool success = false;
  std::string failure_reason;
  // x2 ~ R x1 + t in camera coordinates, |t| = 1: two views fix the baseline's direction only.
  Rigid3d cam2_from_cam1;
  int num_inliers = 0;
  std::vector<char> inliers;  // one entry per match
  // Per inlier, in the order of the matches: the angle in degrees between the two
  // viewing rays of the matched point, which grows with the baseline relative to the
  // point's depth and needs no scale.
  std::vector<double> inlier_parallax_deg;
  RansacStatistics statistics;
};

// Two-view relative pose with known intrinsics: five-point essential-matrix samples
// (Nistér) in LO-RANSAC, each match scored by its Sampson error in pixels, new best
// models and the result refined over their inliers by Levenberg-Marquardt (Cauchy loss,
// scale = max_error). Distortion is removed first; `scores` (optional, one per match)
// order PROSAC sampling. Throws obscura::Error for inconsistent sizes, invalid cameras or
// options; too few or non-finite matches give a failure with a reason.
RelativePoseEstimate estimate_relative_pose(const Camera& camera1, const std::vector<Eigen::Vector2d>& points1,
                                            const Camera& camera2, const std::vector<Eigen::Vector2d>& points2,
                                            const RelativePoseOptions& options, const std::vector<float>& scores = {});

}  // namespace obscura
