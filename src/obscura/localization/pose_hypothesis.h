#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "obscura/geometry/rigid3d.h"

namespace obscura {

// Inlier correspondences (query pixel, reference pixel) of one reference.
using InlierMatches = std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>;

// What a pose stage returns: a pose or why there is none, and what supports it.
struct PoseHypothesis {
  bool localized = false;
  std::string reason;  // why not, when !localized
  Rigid3d cam_from_world;
  int num_inliers = 0;
  int num_points3D = 0;         // LT, and E5+1 with the track check: triangulated tracks
  int num_tracks_agreeing = 0;  // E5+1 with the track check: tracks the pose reprojects
  bool tracks_from_guided_matching = false;  // E5+1: the tracks were completed by guided matching
  std::string solver_fallback;  // "lt (e5p1: why it failed)" when the LT fallback gave the pose
  // Per reference given to the stage, in that order.
  std::vector<InlierMatches> inlier_matches;
};

}  // namespace obscura
