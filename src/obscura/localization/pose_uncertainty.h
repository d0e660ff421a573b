#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/local_triangulation.h"

namespace obscura {

// How precisely the points a pose rests on place it: the covariance of the pose from the
// query points triangulated from the references (the points P3P estimated it from and the
// track check tested it on). A robot that fuses the pose with odometry needs this, and a
// pose that passes every check can still sit anywhere along a direction the points leave
// open: in a street they lie far down the camera's path, and the position along it is
// poorly fixed.
//
// Every observation, in the query and in the references, is taken to have the same
// isotropic pixel noise. Each point's own triangulation uncertainty (from its references'
// observations) is carried into its query residual, so points triangulated over a short
// baseline count less. The noise level is estimated from the residuals of all those
// observations (the query's and the references'), so the covariance is in the units of
// the data rather than an assumed keypoint precision.
struct PoseUncertainty {
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  // Of (ω, c): the rotation perturbed as R <- exp([ω]×) R (radians, about the camera's
  // axes), and the camera centre c in the map's units.
  Matrix6d covariance = Matrix6d::Zero();
  double pixel_sigma = 0;  // the noise level estimated from the residuals
  int num_points = 0;      // the points within the threshold that it rests on

  // Standard deviations along the least determined direction: of the centre, in map
  // units, and of the rotation, in degrees.
  double position_sigma() const;
  double orientation_sigma_deg() const;
  // The unit direction (map coordinates) in which the centre is least determined.
  Eigen::Vector3d least_determined_direction() const;
  // The squared Mahalanobis distance of a centre offset under the centre's covariance:
  // for a calibrated covariance it follows a χ² distribution with 3 degrees of freedom.
  double squared_position_mahalanobis(const Eigen::Vector3d& offset) const;
};

// The uncertainty of `cam_from_world` from the `points` it reprojects within
// `max_reprojection_error_px` (points with a reference observation behind its camera are
// left out). Nothing when fewer than 4 points agree, or when they leave some direction of
// the pose undetermined.
std::optional<PoseUncertainty> pose_uncertainty(const Camera& query_camera, const Rigid3d& cam_from_world,
                                                const std::vector<QueryPoint3D>& points,
                                                const std::vector<PosedReference>& references,
                                                double max_reprojection_error_px);

}  // namespace obscura
