#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "obscura/estimators/ransac_options.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/local_triangulation.h"
#include "obscura/localization/localize_options.h"

namespace obscura {

// Inlier correspondences (query pixel, reference pixel) of one reference.
using InlierMatches = std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>;

// What a pose stage returns: a pose or why there is none, and what supports it.
struct PoseHypothesis {
  bool localized = false;
  std::string reason;  // why not, when !localized
  Rigid3d cam_from_world;
  // E5+1 found a pose and the track check rejected it; cam_from_world is the pose it
  // checked (for judging the check against ground truth, never for answering).
  bool rejected_by_track_check = false;
  int num_inliers = 0;
  RansacStatistics ransac;  // of the estimator that gave the pose (or failed last)
  PoseSolver solver = PoseSolver::kE5p1;  // which solver gave the pose (kE5p1 or kLocalTriangulation)
  int num_points3D = 0;         // LT, and E5+1 with the track check: triangulated tracks
  // The track check (track_check.h): the points it tested and those the pose reprojects.
  // E5+1: the tracks of its inliers (or completed ones); LT: its points seen by three
  // references.
  int num_tracks_checked = 0;
  int num_tracks_agreeing = 0;
  // With the track check's position test: the agreeing points that place the pose.
  std::optional<int> num_tracks_placing;
  // LT: whether its pose passes the track check (decided where its points are known:
  // completed tracks count only the points that can test the pose).
  bool tracks_pass_check = false;
  bool tracks_from_guided_matching = false;  // E5+1: the tracks were completed by guided matching
  // The query points the pose was estimated from (P3P: E5+1's track refinement, LT), indexed
  // into the stage's candidates: the joint refinement and the uncertainty rest on them.
  // Empty where the pose came from no such points (E5+1 without the track check).
  std::vector<QueryPoint3D> support_points;
  std::string solver_fallback;  // "lt (e5p1: why it failed)" when LT gave the pose for e5p1+lt
  // Per reference given to the stage, in that order.
  std::vector<InlierMatches> inlier_matches;
};

}  // namespace obscura
