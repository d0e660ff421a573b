#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "obscura/estimators/pose_estimate.h"
#include "obscura/estimators/ransac_options.h"
#include "obscura/geometry/camera.h"

namespace obscura {

// Correspondences in P3P's minimal sample, and in translation_2pt's (rotation known).
constexpr int kP3PSampleSize = 3;
constexpr int kKnownRotationSampleSize = 2;

struct AbsolutePoseOptions {
  // ransac.max_error is the reprojection error in pixels of `camera`.
  RansacOptions ransac;
  // Fewer inliers than this is a failure ("too few inliers").
  int min_inliers = 6;
  // A world-to-camera rotation known well enough to sample with: then each sample is two
  // correspondences solved for the translation alone (translation_2pt), which is all
  // correct far more often than P3P's three where few correspondences are; the
  // refinement still adjusts all six degrees of freedom.
  std::optional<Eigen::Matrix3d> known_rotation;

  void check() const;
};

// Camera pose from 2D-3D correspondences: P3P (Lambda Twist), or translation_2pt under
// options.known_rotation, in LO-RANSAC, scored by
// reprojection error in pixels (MSAC), every new best model and the result refined by
// Levenberg-Marquardt with a Cauchy loss (scale = max_error) on its inliers.
// points2D are pixels in COLMAP's convention; distortion is removed first, so errors are
// measured in the undistorted image with the camera's fx, fy. `scores` (optional, one per
// correspondence, higher = better) enable PROSAC. Throws obscura::Error when the sizes
// disagree or the options are invalid; degenerate data (fewer than 3 correspondences,
// non-finite values, collinear points) give a failure with a reason.
PoseEstimate estimate_absolute_pose(const Camera& camera, const std::vector<Eigen::Vector2d>& points2D,
                                    const std::vector<Eigen::Vector3d>& points3D, const AbsolutePoseOptions& options,
                                    const std::vector<float>& scores = {});

}  // namespace obscura
