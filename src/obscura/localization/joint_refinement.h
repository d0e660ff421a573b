#pragma once

#include <vector>

#include <Eigen/Core>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/local_triangulation.h"
#include "obscura/localization/pose_hypothesis.h"

namespace obscura {

// One match of the query with a posed reference, used for its epipolar constraint.
struct EpipolarMatch {
  int reference = 0;  // into the references given with it
  Eigen::Vector2d query_point = Eigen::Vector2d::Zero();
  Eigen::Vector2d reference_point = Eigen::Vector2d::Zero();
};

struct JointRefinementOptions {
  double max_reprojection_error_px = 4.0;  // points the initial pose reprojects within this are used
  double max_epipolar_error_px = 2.0;      // matches within this Sampson distance of it are used
  // Cauchy loss scale for both kinds of residual, about the keypoint noise measured on
  // segment borders (0.9-1.0 px, docs/accuracy.md "How precisely a pose is placed"), so
  // that a residual of a few pixels counts little.
  double loss_scale_px = 1.0;
  int max_iterations = 20;
};

struct JointRefinement {
  Rigid3d cam_from_world;
  std::vector<QueryPoint3D> points;    // the points it used
  std::vector<EpipolarMatch> matches;  // the matches it used
};

// The final pose refined on everything that constrains it. The points are the query points
// triangulated from the references that the pose was estimated from (P3P on them places
// it along the camera path, where epipolar constraints barely do). The matches are all the
// other matches with the references: each one's epipolar constraint with the reference's
// known pose pins the rotation and the directions across the path, with many more
// correspondences than the points have (a point needs its query keypoint matched in two
// references). Both residuals are in pixels: the points' reprojection errors, and the
// matches' Sampson distances, minimised by Levenberg-Marquardt under a Cauchy loss. A match
// already in a point's track, with that point's reference, is left out, so that no
// observation counts twice. `matches_per_reference[r]` holds (query pixel, reference
// pixel) pairs with references[r].
JointRefinement refine_on_points_and_matches(const Camera& query_camera, const Rigid3d& initial,
                                             const std::vector<QueryPoint3D>& points,
                                             const std::vector<InlierMatches>& matches_per_reference,
                                             const std::vector<PosedReference>& references,
                                             const JointRefinementOptions& options);

}  // namespace obscura
