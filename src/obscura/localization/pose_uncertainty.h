#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/joint_refinement.h"
#include "obscura/localization/local_triangulation.h"

namespace obscura {

// How precisely what a pose rests on places it: the covariance of the pose from the query
// points triangulated from the references (the points P3P estimated it from and the track
// check tested it on) and, after the joint refinement, the epipolar constraints of the
// other matches it used (joint_refinement.h). A robot that fuses the pose with odometry needs this, and a
// pose that passes every check can still sit anywhere along a direction the points leave
// open: in a street they lie far down the camera's path, and the position along it is
// poorly fixed.
//
// Every observation, in the query and in the references, is taken to have the same
// isotropic pixel noise. Each point's own triangulation uncertainty (from its references'
// observations) is carried into its query residual, so points triangulated over a short
// baseline count less. A match's Sampson distance has that noise too (it is normalised by
// the gradient over both images' pixels). The noise level is estimated from the residuals
// of all those observations (the query's, the references' and the matches'), so the
// covariance is in the units of the data rather than an assumed keypoint precision.
struct PoseUncertainty {
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  // Of (ω, c): the rotation perturbed as R <- exp([ω]×) R (radians, about the camera's
  // axes), and the camera centre c in the map's units.
  Matrix6d covariance = Matrix6d::Zero();
  double pixel_sigma = 0;  // the noise level estimated from the residuals
  int num_points = 0;      // the points within the threshold that it rests on
  int num_matches = 0;     // the matches within theirs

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
// left out) and the `matches` within `max_epipolar_error_px` (Sampson) of it. Nothing when
// fewer than 4 points agree, or when they leave some direction of the pose undetermined.
std::optional<PoseUncertainty> pose_uncertainty(const Camera& query_camera, const Rigid3d& cam_from_world,
                                                const std::vector<QueryPoint3D>& points,
                                                const std::vector<EpipolarMatch>& matches,
                                                const std::vector<PosedReference>& references,
                                                double max_reprojection_error_px, double max_epipolar_error_px);

}  // namespace obscura
