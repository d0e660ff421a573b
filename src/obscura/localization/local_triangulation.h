#pragma once

#include <vector>

#include <Eigen/Core>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/query_tracks.h"

namespace obscura {

struct PosedReference {
  const Camera* camera = nullptr;
  Rigid3d cam_from_world;
};

struct LocalTriangulationOptions {
  double min_angle_deg = 1.0;
  double max_error_px = 4.0;  // reprojection error in every reference used
};

// A query pixel with its 3D point, triangulated from the references that saw it.
struct QueryPoint3D {
  Eigen::Vector2d query_point = Eigen::Vector2d::Zero();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  float confidence = 0;            // the best of its matches
  std::vector<int> references;     // the references whose observations agree with it
  std::vector<Eigen::Vector2d> reference_points;  // their observed pixels
};

// Triangulates each track with two or more references from the references' known poses.
// Tracks whose observations disagree (a wrong match in one reference) are triangulated
// from the largest subset that agrees: every pair of observations proposes a point, the
// pair that most observations reproject onto within max_error_px wins, and the point is
// re-triangulated from those. Tracks without an agreeing pair are dropped.
std::vector<QueryPoint3D> triangulate_query_tracks(const std::vector<QueryTrack>& tracks,
                                                   const std::vector<PosedReference>& references,
                                                   const LocalTriangulationOptions& options);

}  // namespace obscura
